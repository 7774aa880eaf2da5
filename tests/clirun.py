"""The command line run in the test's own process, through its console entry point."""

from __future__ import annotations

import sys

import pytest

from motionkit.cli import main


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """``motionkit ARGS`` through the console entry point: exit code, stdout, stderr."""
    old = sys.argv
    sys.argv = ["motionkit", *args]
    try:
        main()
        code = 0
    except SystemExit as done:
        code = done.code if isinstance(done.code, int) else 1
    finally:
        sys.argv = old
    out, err = capsys.readouterr()
    return code, out, err
