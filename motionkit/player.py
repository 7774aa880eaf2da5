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

from motionkit.bus.base import (
    TORQUE_OFF_ERRORS,
    BusError,
    BusState,
    PipelinedBus,
    ServoBus,
    describe_hardware_error,
)
from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import LimitError, MotionkitError
from motionkit.limits import JointLimits, check_limits
from motionkit.profiles.motion import Playable
from motionkit.retime import stop_ramp, transition
from motionkit.scheduler import Clock, LoopStats, MonotonicClock, Schedule, quiet_collector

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
        # a loop goes on past its last round until the stop ramp takes over; a motion that is
        # not a loop rests on its last pose
        local = self.motion.start_s + t_s - self.lead_s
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


def _at_rest(state: FloatArray) -> bool:
    """No velocity and no acceleration left (to rounding)."""
    return bool(np.abs(state[1:]).max() <= 1e-9)


class _Session:
    """One playback's changing state: where the goals are, how tracking goes, how it ends."""

    def __init__(
        self, program: _Program, limits: JointLimits, stop: StopRequest, tolerance_rad: float, window_s: float
    ) -> None:
        self.program, self.limits, self.stop = program, limits, stop
        self.names = limits.names or ()
        self.tolerance_rad, self.window_s = tolerance_rad, window_s
        self.outcome, self.message = "completed", "the motion ran to its end"
        self.state, self.last_t = program.state(0.0), 0.0  # the last goal sent: its p, v, a and time
        self.ramp: PiecewisePolynomial | None = None  # the stop to rest, once one is under way
        self.ramp_t0 = 0.0
        joints = limits.joints
        self.worst, self.errors_sq, self.reads = np.zeros(joints), np.zeros(joints), 0
        self.over_since: float | None = None
        self.limp: set[int] = set()  # servos torqued off after a hardware error
        self.to_torque_off: list[int] = []

    def fault(self, message: str) -> None:
        if self.outcome != "fault":  # the first fault is the one to report
            self.outcome, self.message = "fault", message

    def goal(self, t_s: float) -> tuple[FloatArray, bool]:
        """The goal for time ``t_s`` and whether it is the last. A stop request, a fault, or a
        loop that ends moving starts the ramp to rest, from the last goal's position, velocity
        and acceleration; where no ramp fits the limits yet, the proven program goes on for
        another cycle and the next one tries again."""
        ending = t_s >= self.program.end_s
        if self.ramp is None and (
            self.stop.requested or self.outcome == "fault" or (ending and not _at_rest(self.state))
        ):
            if self.stop.requested and self.outcome != "fault":
                self.outcome, self.message = "stopped", self.stop.reason
            self.ramp, self.ramp_t0 = stop_ramp(self.state, self.limits), self.last_t
        if self.ramp is not None:
            local = t_s - self.ramp_t0
            self.state = self.ramp.evaluate([min(local, self.ramp.duration_s)])[:, 0, :]
            return self.state[0], local >= self.ramp.duration_s
        self.state = self.program.state(t_s)
        return self.state[0], ending and _at_rest(self.state)

    def take(self, reading: BusState, goal: FloatArray, t_s: float) -> None:
        """A reading taken after ``goal`` was sent: tracking error and hardware errors."""
        error = np.abs(reading.positions_rad - goal)
        self.worst, self.errors_sq = np.maximum(self.worst, error), self.errors_sq + error**2
        self.reads += 1
        for j, bits in enumerate(reading.hardware_errors):
            if bits and j not in self.limp:
                self.fault(f"joint {self.names[j]}: {describe_hardware_error(bits)}")
                if bits & TORQUE_OFF_ERRORS:
                    self.limp.add(j)
                    self.to_torque_off.append(j)
        if not np.any(error > self.tolerance_rad):
            self.over_since = None
            return
        since = t_s if self.over_since is None else self.over_since
        self.over_since = since
        if t_s - since >= self.window_s and self.ramp is None:
            j = int(np.argmax(error))
            self.fault(
                f"joint {self.names[j]} lags its goal by {math.degrees(error[j]):.1f} deg for {t_s - since:.2f} s "
                f"(tolerance {math.degrees(self.tolerance_rad):.0f} deg): "
                "blocked, overloaded or too slow for the motion"
            )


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
    every later problem ends in a smooth stop and a report.

    On a :class:`~motionkit.bus.base.PipelinedBus` the state read is sent right behind the goals
    and its answer taken in the next cycle, after that cycle's goals and read: tracking (and a
    fault it finds) lags by a cycle, but the reply's wire time passes while the host sleeps, and
    the host's own work (parsing, tracking, the log) happens while the line is busy.
    """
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
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise PlayError(f"rate_hz must be finite and > 0, got {rate_hz}")
    if read_every < 0:
        raise PlayError(f"read_every must be >= 0 (0: never read), got {read_every}")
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
    session = _Session(_Program(approach, motion, loops), limits, stop, tracking_tolerance_rad, tracking_window_s)
    ramp = stop_ramp(session.state, limits)  # once before the loop: first calls into numpy cost more
    if ramp is not None:
        ramp.evaluate([0.5 * ramp.duration_s])
    pipe = bus if isinstance(bus, PipelinedBus) else None
    bus.torque(True)
    watchdog = getattr(bus, "arm_watchdog", None)  # buses whose servos have one
    if watchdog is not None:
        watchdog(WATCHDOG_S)
    guard, telemetry = _Guard(limits), _Telemetry(log, names, log_header or [])
    sent = 0
    owed: tuple[int, float, float, FloatArray, float] | None = None  # a cycle whose reading is on its way

    def read(collect: bool) -> BusState | None:
        nonlocal read_every
        try:
            return pipe.collect_state() if collect and pipe is not None else bus.read_state()
        except BusError as err:
            read_every = 0  # keep sending the stop to the servos that still listen
            session.fault(f"{err}; the rest of the chain was stopped smoothly")
            return None

    def settle(cycle: tuple[int, float, float, FloatArray, float], reading: BusState | None) -> None:
        k, scheduled, sent_s, goal, t = cycle
        if reading is not None:
            session.take(reading, goal, t)
        telemetry.row(k, scheduled, sent_s, goal, None if reading is None else reading.positions_rad)

    try:
        with quiet_collector():
            schedule = Schedule(clock, rate_hz)  # its clock starts after the collection
            while True:
                k, deadline = schedule.next()
                t = k / rate_hz
                goal, done = session.goal(t)
                problem = guard.check(t, goal)
                if problem is not None:
                    session.fault(f"runtime guard: {problem}; it was not sent")
                    break  # the last goal sent was within the limits; the servos hold it
                bus.write_goals(goal)  # first: the goals go out as early in the cycle as they can
                sent, session.last_t = sent + 1, t
                cycle = (k, deadline - schedule.t0, clock.now() - schedule.t0, goal, t)
                reading = bool(read_every) and k % read_every == 0
                if reading and pipe is not None:  # right behind the goals, before any other work
                    pipe.request_state(velocities=False)  # the player needs positions only
                if owed is not None:  # the answer to last cycle's read (its bytes taken by the write)
                    settle(owed, read(collect=True))
                    owed = None
                if session.to_torque_off:
                    bus.torque(False, session.to_torque_off)
                    session.to_torque_off = []
                if reading and read_every:  # (a failed read just now stops the reads: it was reported)
                    if pipe is not None:
                        owed = cycle
                    else:
                        settle(cycle, read(collect=False))
                else:
                    settle(cycle, None)
                if progress is not None:  # time into the motion itself (0 during the approach)
                    worst = float(np.degrees(session.worst.max()))
                    progress(max(0.0, t - session.program.lead_s), schedule.stats, worst)
                if done:
                    break
            if owed is not None:
                settle(owed, read(collect=True))
    except BusError as err:
        session.fault(f"{err}; the servos hold their last goal")
    finally:
        telemetry.flush()
    message = session.message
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
    rms = np.sqrt(session.errors_sq / max(session.reads, 1))
    duration = clock.now() - schedule.t0
    return PlayReport(session.outcome, message, schedule.stats, duration, sent, names, session.worst, rms)


__all__ = ["LimitError", "PlayError", "PlayReport", "StopRequest", "play"]
