"""Every exception motionkit raises, in one hierarchy.

Everything a caller can cause derives from :class:`MotionkitError`, so a script can catch one
thing; anything else escaping motionkit is a bug. Below the root, by what a caller does about it:

- :class:`InputError` (also a :class:`ValueError`, as Python callers expect of a bad argument):
  what was given cannot be used — an argument (:class:`KeyframeError` for keyframes and
  interpolation options) or a file (:class:`ProfileError`, naming the file and the place).
- :class:`LimitError`: a motion, or a move, that cannot be brought inside the joint limits.
- :class:`BusError`: the servos could not be reached or commanded (:class:`CommError`: no answer
  or a garbled one; :class:`ServoError`: a servo answered with an error; :class:`PortError`: the
  port named cannot be opened, which is also an input error).
- :class:`PlayError`: playback could not start. :class:`EmulatorError`: the emulator did not
  start. :class:`PlotUnavailable`: plotting needs the optional ``plot`` extra.
  :class:`BenchError`: a benchmark run whose figures would mean nothing.

A wrong type (a string where a :class:`~motionkit.limits.JointLimits` belongs) is a
:class:`TypeError`, as in Python's own functions: a programming mistake, not an input.

The command line maps them to exit codes (``motionkit --help`` lists them): 2 for an
:class:`InputError` or :class:`PlotUnavailable`, 1 for the rest; anything else is an internal
error with an exit code of its own (70).
"""

from __future__ import annotations


class MotionkitError(Exception):
    """Root of every error motionkit raises on purpose."""


class InputError(MotionkitError, ValueError):
    """Something the caller gave (an argument, a file, an option) that cannot be used."""


class KeyframeError(InputError):
    """Keyframes or interpolation options that cannot describe a curve."""


class ProfileError(InputError):
    """A robot or motion file that cannot be used; the message names the file and the place.

    ``file``, ``keyframe`` (index) and ``joint`` (name) say where, when they apply.
    """

    def __init__(self, file: str, message: str, keyframe: int | None = None, joint: str | None = None) -> None:
        where = [file]
        if keyframe is not None:
            where.append(f"keyframe {keyframe}")
        if joint is not None:
            where.append(f"joint {joint}")
        super().__init__(f"{': '.join(where)}: {message}")
        self.file = file
        self.message = message
        self.keyframe = keyframe
        self.joint = joint

    def __reduce__(self) -> tuple[type, tuple[str, str, int | None, str | None]]:  # whole across a pipe
        return type(self), (self.file, self.message, self.keyframe, self.joint)


class LimitError(MotionkitError):
    """A motion that no timing can bring inside its joint limits, or a move that cannot stay
    inside them.

    ``violation`` (a :class:`~motionkit.limits.Violation`, when one limit is at fault) and
    ``remedy`` (what would help) let a caller say it in its own units.
    """

    def __init__(self, message: str, violation: object = None, remedy: str = "") -> None:
        super().__init__(message)
        self.violation, self.remedy = violation, remedy

    def __reduce__(self) -> tuple[type, tuple[str, object, str]]:  # whole across a process's pipe
        return type(self), (str(self), self.violation, self.remedy)


class BusError(MotionkitError):
    """Anything a bus could not do."""


class CommError(BusError):
    """No answer, or a garbled one, after the bus's retries."""

    def __init__(self, message: str, servo_id: int | None = None, instruction: str = "", attempts: int = 0) -> None:
        super().__init__(message)
        self.servo_id, self.instruction, self.attempts = servo_id, instruction, attempts

    def __reduce__(self) -> tuple[type, tuple[str, int | None, str, int]]:  # whole across a process's pipe
        return type(self), (str(self), self.servo_id, self.instruction, self.attempts)


class ServoError(BusError):
    """A servo answered with an error: its hardware error status, or a refused instruction."""

    def __init__(self, message: str, servo_id: int, bits: int = 0) -> None:
        super().__init__(message)
        self.servo_id, self.bits = servo_id, bits  # servo_id -1: not known where it was found

    def __reduce__(self) -> tuple[type, tuple[str, int, int]]:  # whole across a process's pipe
        return type(self), (str(self), self.servo_id, self.bits)


class PortError(BusError, InputError):
    """The port named cannot be used: no such device, another program has it, or a baud rate
    it cannot be set to. A bus error, and the caller's to fix (the command line exits 2)."""


class PlayError(MotionkitError):
    """Playback could not start (nothing moved)."""


class EmulatorError(MotionkitError):
    """The emulator did not start, or does not answer its commands."""


class PlotUnavailable(MotionkitError):
    """Plotting needs matplotlib, the optional ``plot`` extra."""


class BenchError(MotionkitError):
    """A benchmark run that did not go as it must for its figures to mean anything."""


__all__ = [
    "BenchError",
    "BusError",
    "CommError",
    "EmulatorError",
    "InputError",
    "KeyframeError",
    "LimitError",
    "MotionkitError",
    "PlayError",
    "PlotUnavailable",
    "PortError",
    "ProfileError",
    "ServoError",
]
