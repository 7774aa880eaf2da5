"""The exceptions callers act on.

Everything motionkit raises on purpose derives from :class:`MotionkitError`, so a script can
catch one thing. Argument mistakes in the library API are plain :class:`ValueError` subclasses
(``KeyframeError``), because that is what a Python caller expects from a bad argument.
"""

from __future__ import annotations


class MotionkitError(Exception):
    """Root of every error motionkit raises on purpose."""


class KeyframeError(MotionkitError, ValueError):
    """Keyframes or interpolation options that cannot describe a curve."""


class LimitError(MotionkitError):
    """A motion that no timing can bring inside its joint limits."""


class ProfileError(MotionkitError):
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
        self.keyframe = keyframe
        self.joint = joint
