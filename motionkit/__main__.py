"""``python -m motionkit`` is the ``motionkit`` command."""

from motionkit.cli import main

main()
