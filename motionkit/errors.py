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
