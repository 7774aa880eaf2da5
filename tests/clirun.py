"""The one way the tests run the command line: in the test's own process, through its console
entry point (so every exit code and error message is the one a user gets)."""

from __future__ import annotations

import contextlib
import io
import os
import sys
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import pytest

from motionkit.cli import main


@dataclass(frozen=True)
class Result:
    """What a run of ``motionkit`` gave: its exit code, what it printed on each stream, and both."""

    exit_code: int
    stdout: str
    stderr: str

    @property
    def output(self) -> str:
        """stdout, then stderr."""
        return self.stdout + self.stderr


@contextlib.contextmanager
def _environment(env: Mapping[str, str] | None) -> Iterator[None]:
    saved = dict(os.environ)
    os.environ.update(env or {})
    try:
        yield
    finally:
        os.environ.clear()
        os.environ.update(saved)


def _exit_code(args: Sequence[str]) -> int:
    old = sys.argv
    sys.argv = ["motionkit", *args]
    try:
        main()
        return 0
    except SystemExit as done:
        return done.code if isinstance(done.code, int) else 1
    finally:
        sys.argv = old


def invoke(args: Sequence[str], env: Mapping[str, str] | None = None) -> Result:
    """``motionkit ARGS`` (with ``env`` added to the environment), its output captured here."""
    out, err = io.StringIO(), io.StringIO()
    with _environment(env), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = _exit_code(args)
    return Result(code, out.getvalue(), err.getvalue())


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """``motionkit ARGS`` with pytest's capture: exit code, stdout, stderr."""
    code = _exit_code(args)
    out, err = capsys.readouterr()
    return code, out, err
