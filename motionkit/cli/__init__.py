"""The ``motionkit`` command line: :mod:`motionkit.cli.app` holds the frame (exit codes, the
one-line error, the entry point); each other module is one group of commands, registered on
the app as it is imported, in the order ``motionkit --help`` lists them."""

import importlib

from motionkit.cli.app import EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_LIMIT, app, main, unwrap_help

for _group in ("motions", "views", "imports", "hardware", "bench"):
    importlib.import_module(f"motionkit.cli.{_group}")
unwrap_help(app)

__all__ = ["EXIT_INPUT", "EXIT_INTERNAL", "EXIT_INTERRUPTED", "EXIT_LIMIT", "app", "main"]
