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
from motionkit.live import LiveRobot, LiveState, Move, MoveReport, connect
from motionkit.moves import JointState, MoveGenerator
from motionkit.player import PlayReport, StopRequest, play
from motionkit.profiles import load_motion, load_robot
from motionkit.retime import Retiming, fit_to_limits
from motionkit.stream import Samples, Setpoint, sample, stream

if TYPE_CHECKING:
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.bus.sim import SimBus

__version__ = "0.1.0"

# the buses are imported on first use: a script that only fits and checks curves pays nothing for them
_BUSES = {"DynamixelBus": "motionkit.bus.dynamixel", "SimBus": "motionkit.bus.sim"}


def __getattr__(name: str) -> Any:
    if name in _BUSES:
        import importlib

        return getattr(importlib.import_module(_BUSES[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
    "Retiming",
    "Samples",
    "ServoError",
    "Setpoint",
    "SimBus",
    "StopRequest",
    "Violation",
    "check_limits",
    "connect",
    "continuity_report",
    "fit_to_limits",
    "interpolate",
    "load_motion",
    "load_robot",
    "method_options",
    "methods",
    "play",
    "sample",
    "shipped",
    "stream",
]
