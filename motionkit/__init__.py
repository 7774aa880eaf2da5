"""motionkit: joint-angle keyframes to smooth, limit-proven setpoint streams for servos.

A live robot for scripts: ``with connect("robot.toml") as robot: robot.goto(pose_deg=...)``
(non-blocking moves, new targets mid-motion; see :mod:`motionkit.live`).

The engine, top to bottom::

    interpolate(times_s, poses_rad, method=...)  -> PiecewisePolynomial
    continuity_report(curve)                      -> ContinuityReport
    check_limits(curve, JointLimits(...))         -> LimitReport   (exact, not sampled)
    fit_to_limits(times_s, poses_rad, limits)     -> Retiming
    stream(curve, rate_hz) / sample(curve, rate_hz)

and from files: ``load_robot("robot.toml")``, ``load_motion("tripod.toml").curve()`` (the robots
and motions shipped with motionkit: ``shipped("hexapod/tripod.toml")``);
``methods()`` names every interpolation method with its options. The buses (``SimBus``, the
servo model; ``DynamixelBus``, real servos or the emulator) are imported on first use. Every
error is a :class:`MotionkitError` (see :mod:`motionkit.errors`).
"""

from typing import TYPE_CHECKING, Any

from motionkit.continuity import ContinuityReport, continuity_report
from motionkit.curve import JointCurve, PiecewisePolynomial
from motionkit.errors import (
    BusError,
    CommError,
    InputError,
    KeyframeError,
    LimitError,
    MotionkitError,
    PlayError,
    PortError,
    ProfileError,
    ServoError,
)
from motionkit.families import INTERPOLATING, interpolate, method_options, methods
from motionkit.files import shipped
from motionkit.limits import JointLimits, LimitReport, Violation, check_limits
from motionkit.stream import Samples, Setpoint, sample, stream

if TYPE_CHECKING:
    from motionkit import compose
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.bus.sim import SimBus
    from motionkit.live import Layer, LiveRobot, LiveState, Move, MoveReport, connect
    from motionkit.moves import JointState, MoveGenerator
    from motionkit.player import PlayReport, StopRequest, play
    from motionkit.profiles import load_motion, load_robot
    from motionkit.puppet import PuppetReport, puppeteer
    from motionkit.retime import Retiming, fit_to_limits

__version__ = "0.1.0"

# Imported on first use: a script that fits and checks curves pays nothing for the files, the
# move generator (Ruckig), the player, the live robot (its process and shared memory) or the
# buses; ``import motionkit`` costs little more than numpy (``motionkit bench import``).
_LAZY = {
    "DynamixelBus": "motionkit.bus.dynamixel",
    "SimBus": "motionkit.bus.sim",
    "LiveRobot": "motionkit.live",
    "LiveState": "motionkit.live",
    "Move": "motionkit.live",
    "MoveReport": "motionkit.live",
    "connect": "motionkit.live",
    "Layer": "motionkit.live",
    "PuppetReport": "motionkit.puppet",
    "puppeteer": "motionkit.puppet",
    "JointState": "motionkit.moves",
    "MoveGenerator": "motionkit.moves",
    "PlayReport": "motionkit.player",
    "StopRequest": "motionkit.player",
    "play": "motionkit.player",
    "load_motion": "motionkit.profiles",
    "load_robot": "motionkit.profiles",
    "Retiming": "motionkit.retime",
    "fit_to_limits": "motionkit.retime",
}


def __getattr__(name: str) -> Any:
    if name == "compose":  # the composition functions, as a module: mk.compose.crossfade(...)
        import importlib

        return importlib.import_module("motionkit.compose")
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value  # once: the next look-up is an ordinary attribute
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY, "compose"})


__all__ = [
    "INTERPOLATING",
    "BusError",
    "CommError",
    "ContinuityReport",
    "DynamixelBus",
    "InputError",
    "JointCurve",
    "JointLimits",
    "JointState",
    "KeyframeError",
    "Layer",
    "LimitError",
    "LimitReport",
    "LiveRobot",
    "LiveState",
    "MotionkitError",
    "Move",
    "MoveGenerator",
    "MoveReport",
    "PiecewisePolynomial",
    "PlayError",
    "PlayReport",
    "PortError",
    "ProfileError",
    "PuppetReport",
    "Retiming",
    "Samples",
    "ServoError",
    "Setpoint",
    "SimBus",
    "StopRequest",
    "Violation",
    "check_limits",
    "compose",
    "connect",
    "continuity_report",
    "fit_to_limits",
    "interpolate",
    "load_motion",
    "load_robot",
    "method_options",
    "methods",
    "play",
    "puppeteer",
    "sample",
    "shipped",
    "stream",
]
