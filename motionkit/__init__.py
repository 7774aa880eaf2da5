"""motionkit: joint-angle keyframes to smooth, limit-proven setpoint streams for servos.

A live robot for scripts: ``with connect("robot.toml") as robot: robot.goto(pose_deg=...)``
(non-blocking moves, new targets mid-motion; see :mod:`motionkit.live`).

The engine, top to bottom::

    interpolate(times_s, poses_rad, method=...)  -> PiecewisePolynomial
    continuity_report(curve)                      -> ContinuityReport
    check_limits(curve, JointLimits(...))         -> LimitReport   (exact, not sampled)
    fit_to_limits(times_s, poses_rad, limits)     -> Retiming
    stream(curve, rate_hz) / sample(curve, rate_hz)

and from files: ``load_robot("robot.toml")``, ``load_motion("tripod.toml").curve()``.
"""

from motionkit.continuity import ContinuityReport, continuity_report
from motionkit.curve import PiecewisePolynomial
from motionkit.errors import KeyframeError, LimitError, MotionkitError
from motionkit.families import INTERPOLATING, METHODS, interpolate, method_options
from motionkit.limits import JointLimits, LimitReport, Violation, check_limits
from motionkit.live import LiveRobot, LiveState, Move, MoveReport, connect
from motionkit.moves import JointState, MoveGenerator
from motionkit.player import PlayReport, StopRequest, play
from motionkit.profiles import load_motion, load_robot
from motionkit.retime import Retiming, fit_to_limits
from motionkit.stream import Samples, Setpoint, sample, stream

__version__ = "0.1.0"

__all__ = [
    "INTERPOLATING",
    "METHODS",
    "ContinuityReport",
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
    "PlayReport",
    "Retiming",
    "Samples",
    "Setpoint",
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
    "play",
    "sample",
    "stream",
]
