"""The player: the one real-time loop that streams a curve to a bus, safely.

From where the robot is, a C2 approach fitted to the limits; then the motion, sampled at each
tick's scheduled time; every goal checked before it is sent; tracking watched; and on a stop
request or a fault, a deceleration to rest within the limits, then hold (or torque off).
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import IO

import numpy as np

from motionkit.bus.base import BusError, BusState, ServoBus, describe_hardware_error
from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import LimitError, MotionkitError
from motionkit.limits import JointLimits, check_limits
from motionkit.profiles.motion import Playable
from motionkit.retime import transition
from motionkit.scheduler import Clock, LoopStats, MonotonicClock, Schedule

FLUSH_S = 0.1  # the telemetry log is flushed at least this often
# During playback the servos' bus watchdog is armed this long: a host that dies (or stalls this
# long) leaves servos that stop by themselves.
WATCHDOG_S = 0.5
_GUARD_SLACK = 1e-6  # relative: finite differences of a proven curve stay inside to rounding


class PlayError(MotionkitError):
    """Playback could not start (nothing moved)."""


@dataclass
class StopRequest:
    """Set ``requested`` (from a signal handler, say) to end playback with a smooth stop."""

    requested: bool = False
    reason: str = "stop requested"

    def __call__(self, reason: str = "stop requested") -> None:
        self.requested, self.reason = True, reason


@dataclass(frozen=True)
class PlayReport:
    """How playback went. ``outcome``: completed, stopped (on request) or fault."""

    outcome: str
    message: str
    stats: LoopStats
    duration_s: float
    goals_sent: int
    names: tuple[str, ...]
    max_tracking_rad: FloatArray
    rms_tracking_rad: FloatArray

    @property
    def ok(self) -> bool:
        return self.outcome != "fault"


class _Program:
    """Approach, then the motion (a number of loops, or forever), as one function of time."""

    def __init__(self, approach: PiecewisePolynomial, motion: PiecewisePolynomial, loops: int | None) -> None:
        self.approach, self.motion = approach, motion
        self.lead_s = approach.duration_s
        self.end_s = math.inf if loops is None else self.lead_s + motion.duration_s * loops

    def state(self, t_s: float) -> FloatArray:
        """(3, joints): position, velocity, acceleration at ``t_s`` from the start."""
        if t_s < self.lead_s:
            result: FloatArray = self.approach.evaluate([self.approach.start_s + t_s])[:, 0, :]
            return result
        local = self.motion.start_s + min(t_s, self.end_s) - self.lead_s
        if not self.motion.periodic:
            local = min(local, self.motion.end_s)
        state: FloatArray = self.motion.evaluate([local])[:, 0, :]
        return state


@dataclass
class _Guard:
    """Checks each goal against the limits and the goals before it (finite differences)."""

    limits: JointLimits
    history: list[tuple[float, FloatArray]] = field(default_factory=list)

    def check(self, t_s: float, goal: FloatArray) -> str | None:
        names = self.limits.names or ()
        bad = np.flatnonzero((goal < self.limits.min_rad - 1e-9) | (goal > self.limits.max_rad + 1e-9))
        if bad.size:
            j = int(bad[0])
            return f"joint {names[j]}: goal {math.degrees(goal[j]):.2f} deg is outside its limits"
        if self.history:
            t1, g1 = self.history[-1]
            v = (goal - g1) / (t_s - t1)
            over = np.flatnonzero(np.abs(v) > self.limits.max_velocity_rad_s * (1 + _GUARD_SLACK) + 1e-9)
            if over.size:
                j = int(over[0])
                return f"joint {names[j]}: goals imply {math.degrees(v[j]):.1f} deg/s, beyond its limit"
            if len(self.history) > 1:
                t2, g2 = self.history[-2]
                a = 2 * (v - (g1 - g2) / (t1 - t2)) / (t_s - t2)
                over = np.flatnonzero(np.abs(a) > self.limits.max_acceleration_rad_s2 * (1 + _GUARD_SLACK) + 1e-6)
                if over.size:
                    j = int(over[0])
                    return f"joint {names[j]}: goals imply {math.degrees(a[j]):.0f} deg/s^2, beyond its limit"
        self.history = [*self.history[-1:], (t_s, goal)]
        return None


class _Telemetry:
    """Per cycle: scheduled and actual send time, commanded and measured positions (deg)."""

    def __init__(self, out: IO[str] | None, names: tuple[str, ...], header: list[str]) -> None:
        self.out, self.last_flush = out, time.monotonic()
        if out is not None:
            for line in header:
                out.write(f"# {line}\n")
            columns = [
                "cycle",
                "scheduled_s",
                "sent_s",
                *(f"{n}_cmd_deg" for n in names),
                *(f"{n}_meas_deg" for n in names),
            ]
            out.write(",".join(columns) + "\n")
            out.flush()

    def row(self, k: int, scheduled: float, sent: float, goal: FloatArray, measured: FloatArray | None) -> None:
        if self.out is None:
            return
        meas = np.degrees(measured) if measured is not None else np.full(goal.size, np.nan)
        cells = [
            str(k),
            f"{scheduled:.6f}",
            f"{sent:.6f}",
            *(f"{v:.4f}" for v in np.degrees(goal)),
            *(f"{v:.4f}" for v in meas),
        ]
        self.out.write(",".join(cells) + "\n")
        if time.monotonic() - self.last_flush >= FLUSH_S:
            self.flush()

    def flush(self) -> None:
        if self.out is not None:
            self.out.flush()
            self.last_flush = time.monotonic()


def _stop_curve(state: FloatArray, limits: JointLimits) -> PiecewisePolynomial:
    """From (p, v, a) to rest, within the limits: coast to where braking at full deceleration
    would stop, kept inside the position limits."""
    p, v = state[0], state[1]
    brake = np.abs(v) / limits.max_acceleration_rad_s2
    target = np.clip(p + 0.5 * v * brake, limits.min_rad, limits.max_rad)
    return transition(state, np.stack([target, np.zeros_like(p), np.zeros_like(p)]), limits)


def _check_reading(
    reading: BusState,
    error: FloatArray,
    t_s: float,
    over_since: float | None,
    names: tuple[str, ...],
    tolerance_rad: float,
    window_s: float,
) -> tuple[str | None, float | None]:
    """A fault to stop for (or None), and since when tracking has been out of tolerance."""
    faulted = [i for i, bits in enumerate(reading.hardware_errors) if bits]
    if faulted:
        j = faulted[0]
        return f"joint {names[j]}: {describe_hardware_error(reading.hardware_errors[j])}", over_since
    if not np.any(error > tolerance_rad):
        return None, None
    since = t_s if over_since is None else over_since
    if t_s - since < window_s:
        return None, since
    j = int(np.argmax(error))
    return (
        f"joint {names[j]} lags its goal by {math.degrees(error[j]):.1f} deg for {t_s - since:.2f} s "
        f"(tolerance {math.degrees(tolerance_rad):.0f} deg): blocked, overloaded or too slow for the motion"
    ), since


def play(
    curve: PiecewisePolynomial | Playable,
    bus: ServoBus,
    limits: JointLimits | None = None,
    rate_hz: float = 200.0,
    loops: int | None = 1,
    speed: float = 1.0,
    clock: Clock | None = None,
    stop: StopRequest | None = None,
    log: IO[str] | None = None,
    log_header: list[str] | None = None,
    torque_off_at_end: bool = False,
    tracking_tolerance_rad: float = math.radians(25.0),
    tracking_window_s: float = 0.25,
    read_every: int = 1,
    progress: Callable[[float, LoopStats, float], None] | None = None,
) -> PlayReport:
    """Play a curve (with ``limits``) or a loaded motion (its own limits) on an open ``bus``;
    see the module docstring. Raises PlayError when playback cannot start (nothing moves);
    every later problem ends in a smooth stop and a report."""
    if isinstance(curve, Playable):
        limits = limits or curve.limits
        curve = curve.curve()
    if limits is None:
        raise PlayError("a curve needs its JointLimits to be played")
    clock = clock or MonotonicClock()
    stop = stop or StopRequest()
    if loops is not None and loops > 1 and not curve.periodic:
        raise PlayError(f"loops={loops} needs a looping motion")
    if loops is None and not curve.periodic:
        raise PlayError("forever needs a looping motion")
    if not (math.isfinite(speed) and speed > 0):
        raise PlayError(f"speed must be > 0, got {speed}")
    motion = curve.time_scaled(1.0 / speed) if speed != 1.0 else curve
    report = check_limits(motion, limits)
    if not report.ok:
        raise PlayError(f"at speed {speed:g} the motion breaks its limits: {report.violations[0]}; nothing was sent")
    names = limits.names or ()
    present = bus.read_state()
    outside = np.flatnonzero((present.positions_rad < limits.min_rad) | (present.positions_rad > limits.max_rad))
    if outside.size:
        j = int(outside[0])
        raise PlayError(
            f"joint {names[j]} is at {math.degrees(present.positions_rad[j]):.1f} deg, outside its limits "
            f"{math.degrees(limits.min_rad[j]):.0f}..{math.degrees(limits.max_rad[j]):.0f}; move it by hand first"
        )
    start = np.stack([present.positions_rad, np.zeros(limits.joints), np.zeros(limits.joints)])
    first = motion.evaluate([motion.start_s])[:, 0, :]
    try:
        approach = transition(start, first, limits)
    except ValueError as err:
        raise PlayError(f"no approach to the first pose meets the limits: {err}") from None
    program = _Program(approach, motion, loops)
    bus.torque(True)
    watchdog = getattr(bus, "arm_watchdog", None)  # buses whose servos have one
    if watchdog is not None:
        watchdog(WATCHDOG_S)
    guard, telemetry = _Guard(limits), _Telemetry(log, names, log_header or [])
    schedule = Schedule(clock, rate_hz)
    errors_sq, worst = np.zeros(limits.joints), np.zeros(limits.joints)
    reads, over_since = 0, None
    outcome, message, sent = "completed", "the motion ran to its end", 0
    state, last_t = program.state(0.0), 0.0
    stop_curve: PiecewisePolynomial | None = None
    stop_t0 = 0.0
    try:
        while True:
            k, deadline = schedule.next()
            t = k / rate_hz
            ended = stop_curve is None and t >= program.end_s and np.abs(state[1:]).max() > 1e-9
            if stop_curve is None and (stop.requested or outcome == "fault" or ended):
                if stop.requested and outcome != "fault":
                    outcome, message = "stopped", stop.reason
                # a stop request, a fault, or a loop that ends moving: decelerate to rest
                stop_curve, stop_t0 = _stop_curve(state, limits), last_t  # from the last goal's state
            if stop_curve is not None:
                local = min(t - stop_t0, stop_curve.duration_s)
                state = stop_curve.evaluate([local])[:, 0, :]
                done = t - stop_t0 >= stop_curve.duration_s
            else:
                state = program.state(t)
                done = t >= program.end_s
            goal = state[0]
            problem = guard.check(t, goal)
            if problem is not None:
                outcome, message = "fault", f"runtime guard: {problem}; it was not sent"
                break  # the last goal sent was within the limits; the servos hold it
            bus.write_goals(goal)
            sent, last_t = sent + 1, t
            measured = None
            if read_every and k % read_every == 0:
                try:
                    reading: BusState = bus.read_state()
                except BusError as err:
                    read_every = 0  # keep sending the stop to the servos that still listen
                    if outcome != "fault":
                        outcome, message = "fault", f"{err}; the rest of the chain was stopped smoothly"
                    reading = None  # type: ignore[assignment]
                if reading is not None:
                    measured = reading.positions_rad
                    error = np.abs(measured - goal)
                    worst, errors_sq, reads = np.maximum(worst, error), errors_sq + error**2, reads + 1
                    fault = _check_reading(
                        reading, error, t, over_since, names, tracking_tolerance_rad, tracking_window_s
                    )
                    over_since = fault[1]
                    if fault[0] and outcome != "fault" and stop_curve is None:
                        outcome, message = "fault", fault[0]
            telemetry.row(k, deadline - schedule.t0, clock.now() - schedule.t0, goal, measured)
            if progress is not None:  # time into the motion itself (0 during the approach)
                progress(max(0.0, t - program.lead_s), schedule.stats, float(np.degrees(worst.max())))
            if done:
                break
    except BusError as err:
        outcome, message = "fault", f"{err}; the servos hold their last goal"
    finally:
        telemetry.flush()
    if watchdog is not None:
        try:
            watchdog(None)
        except BusError as err:
            message += f"; clearing the bus watchdog failed: {err}"
    if torque_off_at_end:
        try:
            bus.torque(False)
        except BusError as err:
            message += f"; torque off failed: {err}"
    # one round trip, so every write before it has reached the servos; a failure here was
    # already reported, or the chain is gone: nothing more to do
    with contextlib.suppress(BusError):
        bus.read_state()
    rms = np.sqrt(errors_sq / max(reads, 1))
    duration = clock.now() - schedule.t0
    return PlayReport(outcome, message, schedule.stats, duration, sent, names, worst, rms)


__all__ = ["LimitError", "PlayError", "PlayReport", "StopRequest", "play"]
