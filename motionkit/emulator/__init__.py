"""The servo-chain emulator: a separate process that is a chain of servos on a pseudo-terminal.

Use :class:`Emulator` to start and stop one from Python (tests and ``motionkit play`` do), or
``motionkit emulate --robot robot.toml`` from a terminal.
"""

from __future__ import annotations

import select
import subprocess
import sys
from pathlib import Path
from types import TracebackType

from motionkit.errors import MotionkitError


class EmulatorError(MotionkitError):
    """The emulator did not start."""


class Emulator:
    """``with Emulator("robot.toml") as emu: ... emu.port ...``; extra arguments are passed to
    ``motionkit emulate`` (e.g. ``["--drop", "0.1"]``)."""

    def __init__(self, robot: str | Path, trace: str | Path | None = None, extra: list[str] | None = None) -> None:
        self.command = [sys.executable, "-m", "motionkit", "emulate", "--robot", str(robot)]
        if trace is not None:
            self.command += ["--trace", str(trace)]
        self.command += extra or []
        self.process: subprocess.Popen[str] | None = None
        self.port = ""

    def __enter__(self) -> Emulator:
        self.process = subprocess.Popen(self.command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert self.process.stdout is not None
        ready, _, _ = select.select([self.process.stdout], [], [], 30.0)
        line = self.process.stdout.readline().strip() if ready else ""
        if not line.startswith("/dev/"):
            self.stop()
            errors = self.process.stderr.read() if self.process.stderr else ""
            raise EmulatorError(f"the emulator did not start: {errors.strip() or 'no device path printed'}")
        self.port = line
        return self

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None, tb: TracebackType | None) -> None:
        self.stop()
