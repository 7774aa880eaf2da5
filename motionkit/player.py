"""The player: the one real-time loop that streams a curve to a bus, safely.

From where the robot is, a move of the move generator to the motion's first state; then the
motion, each goal for the time it goes out; every goal checked before it is sent; tracking
watched; after a gap in the goals (the host stalled, the bus retried) the servos are taken at
rest where they stood and the motion rejoined from there; and on a stop request or a fault, a
deceleration to rest within the limits, then hold (or torque off). The same loop runs a live
robot (:mod:`motionkit.live`), whose script changes the timeline while it runs.
"""

from __future__ import annotations

import contextlib
import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import IO, Any, NamedTuple

import numpy as np

from motionkit.bus.base import TORQUE_OFF_ERRORS, BusState, PipelinedBus, ServoBus, describe_hardware_error
from motionkit.curve import FloatArray, JointCurve, PiecewisePolynomial
from motionkit.errors import BusError, LimitError, MotionkitError, PlayError, ServoError
from motionkit.layers import LayerSum, LiveLayer, faded_in_again
from motionkit.limits import JointLimits, check_limits
from motionkit.moves import JointState, MoveGenerator, at_rest
from motionkit.profiles.motion import Playable
from motionkit.scheduler import Clock, LoopStats, MonotonicClock, Schedule, quiet_collector
from motionkit.stream import check_loops
from motionkit.timeline import Piece, Timeline, hold

FLUSH_S = 0.1  # the telemetry log is flushed at least this often
# During playback the servos' bus watchdog is armed this long: a host that dies (or stalls this
# long) leaves servos that stop by themselves.
WATCHDOG_S = 0.5
_GUARD_SLACK = 1e-6  # relative: finite differences of a proven curve stay inside to rounding
_SAME_TIME_S = 1e-6  # two goals this close in time are for the same time
# Goals that stop for longer than two periods, and at least this long, are a gap (the host
# stalled, or the bus retried): the servos stand at the last goal, at rest (a position-controlled
# servo whose goal stops changing closes on it within milliseconds), and the goals go on from
# there. Shorter pauses are the staircase every player at 100 Hz sends anyway, and a loop that
# cannot keep its rate (asked more than the bus carries) is slow, not stalled.
_GAP_MIN_S = 0.010
# A joint further than this from its goal for this long is a tracking fault (blocked, overloaded).
TRACKING_TOLERANCE_RAD = math.radians(25.0)
READ_SHARE = 0.4  # of a period, the longest a servo-by-servo (Protocol 1.0) read may take
TRACKING_WINDOW_S = 0.25
# A joint this far from its goal (or half the tracking tolerance, if less) is how servos whose bus
# watchdog tripped unseen look (standing still, answering reads): their watchdog is read back, at
# most once every WATCHDOG_S. A small motion never lags by the tolerance itself.
SUSPECT_LAG_RAD = math.radians(3.0)
RATE_WINDOW_S = 1.0  # the achieved rate a live robot publishes is over this long
# A loop that sends fewer than this share of its goals a second, or has this many gaps a second
# in them (each takes the servos at rest: a motion gapped that often never gets going), for
# OVERLOAD_WINDOWS windows in a row is overloaded (another program takes the CPU, or the rate is
# beyond the machine): it stops smoothly with a fault that says so, rather than never arrive.
OVERLOAD_SHARE = 0.5
OVERLOAD_GAPS = 10
OVERLOAD_WINDOWS = 2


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
    gaps: int = 0  # times the goals stopped (the host stalled, the bus retried) and went on from rest
    scheduling: str = ""  # how the OS scheduled the loop (a live robot's loop process says)

    @property
    def ok(self) -> bool:
        """Whether playback ended without a fault (completed, or stopped on request)."""
        return self.outcome != "fault"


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
        if self.history and t_s - self.history[-1][0] < _SAME_TIME_S:
            # a cycle begun at the time of the one before (catching up on a late one): the same
            # time on the same curve is the same goal, and a difference over no time is no velocity
            t1, g1 = self.history[-1]
            moved = np.flatnonzero(np.abs(goal - g1) > self.limits.max_velocity_rad_s * _SAME_TIME_S + 1e-9)
            if moved.size:
                j = int(moved[0])
                return (
                    f"joint {names[j]}: a goal {math.degrees(goal[j] - g1[j]):.3f} deg from the last at the same time"
                )
            return None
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

    def rest(self) -> None:
        """After a gap the servos stand at the last goal: the goals before it no longer count."""
        self.history = self.history[-1:]


class Telemetry:
    """Per cycle: the tick's deadline, when its goal was sent (the write returned), commanded and
    measured positions (deg), and last the loop time the goal was planned for (taken just before
    the write; they differ by the write's own time, or by a stall of the host inside it)."""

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
                "planned_s",
            ]
            out.write(",".join(columns) + "\n")
            out.flush()

    def row(self, cycle: Cycle, measured: FloatArray | None) -> None:
        """One cycle's row: its times, goals and (when read) measured positions, degrees."""
        if self.out is None:
            return
        meas = np.degrees(measured) if measured is not None else np.full(cycle.goal_rad.size, np.nan)
        cells = [
            str(cycle.k),
            f"{cycle.due_s:.6f}",
            f"{cycle.sent_s:.6f}",
            *(f"{v:.4f}" for v in np.degrees(cycle.goal_rad)),
            *(f"{v:.4f}" for v in meas),
            f"{cycle.t_s:.6f}",
        ]
        self.out.write(",".join(cells) + "\n")
        if time.monotonic() - self.last_flush >= FLUSH_S:
            self.flush()

    def flush(self) -> None:
        """Write out what is buffered (the log is readable after the process is killed)."""
        if self.out is not None:
            self.out.flush()
            self.last_flush = time.monotonic()


class Cycle(NamedTuple):
    """One cycle of the loop, as its log row gives it: its number, when it was due and when its
    goals went out (s into the loop), the goals (rad) and the time they are for."""

    k: int
    due_s: float
    sent_s: float
    goal_rad: FloatArray
    t_s: float


class Tracking:
    """How far the measured positions trail the goals: the worst and the root-mean-square error
    per joint, each joint's error at its last reading, and since when some joint has been
    beyond ``tolerance_rad`` (a fault after ``window_s`` of it)."""

    def __init__(self, joints: int, tolerance_rad: float, window_s: float) -> None:
        self.tolerance_rad, self.window_s = tolerance_rad, window_s
        self.worst, self.errors_sq, self.reads = np.zeros(joints), np.zeros(joints), np.zeros(joints)
        self.last_error = np.zeros(joints)
        self.over_since: float | None = None
        self.measured: FloatArray | None = None  # the last measured positions, and when
        self.measured_t = math.nan

    def take(self, reading: BusState, goal: FloatArray, t_s: float) -> None:
        """A reading taken after ``goal`` was sent (a joint not read this time keeps its last error)."""
        self.measured, self.measured_t = reading.positions_rad, t_s
        fresh = np.ones(goal.size, dtype=bool) if reading.fresh is None else reading.fresh
        now = np.where(fresh, np.abs(reading.positions_rad - goal), 0.0)  # only what was read just now
        self.worst, self.errors_sq = np.maximum(self.worst, now), self.errors_sq + now**2
        self.reads = self.reads + fresh
        self.last_error = np.where(fresh, now, self.last_error)
        if not np.any(self.last_error > self.tolerance_rad):
            self.over_since = None
        elif self.over_since is None:
            self.over_since = t_s

    def lagging(self, t_s: float) -> tuple[int, float] | None:
        """The joint furthest behind and for how long (s), once some joint has been beyond the
        tolerance for the window; None before."""
        if self.over_since is None or t_s - self.over_since < self.window_s:
            return None
        return int(np.argmax(self.last_error)), t_s - self.over_since

    def rms(self) -> FloatArray:
        """Root-mean-square tracking error per joint, over its readings."""
        result: FloatArray = np.sqrt(self.errors_sq / np.maximum(self.reads, 1))
        return result


class Session:
    """One playback's changing state: where the goals are, how tracking goes, how it ends."""

    def __init__(
        self, timeline: Timeline, limits: JointLimits, stop: StopRequest, tolerance_rad: float, window_s: float
    ) -> None:
        self.timeline, self.limits, self.stop = timeline, limits, stop
        self.names = limits.names or ()
        self.tracking = Tracking(limits.joints, tolerance_rad, window_s)
        self.outcome, self.message = "completed", "the motion ran to its end"
        self.fault_error: MotionkitError | None = None  # the fault as an error, for a live robot to raise
        self.state, self.last_t = timeline.state(0.0), 0.0  # the last goal sent: its p, v, a and time
        self.last_sent = 0.0  # when that goal had gone out (the write returned)
        self.last_bus = 0.0  # when a call to the bus last returned
        self.stopping = False  # the stop to rest is under way
        self.endless = False  # a live robot: holds when the timeline ends, until closed
        self.gaps = 0
        self.delays: dict[int, float] = {}  # owner -> how much later gaps made its timed pieces end
        self.limp: set[int] = set()  # servos torqued off after a hardware error
        self.to_torque_off: list[int] = []
        # the joints whose servos' bus watchdog has tripped, read back from the bus (where it has one)
        self.tripped: Callable[[], tuple[int, ...]] | None = None
        self.watchdog_read_s = -math.inf  # when (loop time) it was last read back
        # a live robot's layers, added to the timeline's state each cycle (motionkit.layers); a new
        # tuple each change, and ``layers_version`` counts the changes, so a plan made on them can tell
        self.layers: tuple[LiveLayer, ...] = ()
        self.layers_version = 0
        # the layers' sum, laid out for the tuple it holds (by the planner for a plan's layers; here
        # only when layers end or come back after a gap)
        self.layer_sum: LayerSum | None = None
        self.layer_endings: list[tuple[int, bool, str, float]] = []  # (owner, completed, why, loop time)
        self.beside: MoveGenerator | None = None  # moves within what the layers leave (after a gap)

    def fault(self, message: str, error: MotionkitError | None = None) -> None:
        """The first fault is the one to report: its words, and the error it is (a PlayError
        unless a bus error or a servo's says otherwise), with the same words."""
        if self.outcome != "fault":
            self.outcome, self.message = "fault", message
            raised = copy.copy(error) if error is not None else PlayError(message)
            raised.args = (message,)
            self.fault_error = raised

    def gap(self, t_s: float) -> float:
        """How long the line went without a goal before loop time ``t_s``: since the last goal
        went out, or between its planning and its going out (the host stalled in the write)."""
        return max(t_s - self.last_sent, self.last_sent - self.last_t)

    def silence(self, t_s: float) -> float:
        """How long the host left the line quiet before loop time ``t_s`` (retries inside a bus
        call are not quiet: the servos heard them, and so did their watchdog)."""
        return max(t_s - max(self.last_bus, self.last_sent), self.last_sent - self.last_t)

    def rejoin(self, t_s: float, watchdog_s: float | None) -> None:
        """After a gap the servos stand at the last goal: from there, at rest, a move back onto
        the timeline (which resumes later by the gap), or, during a stop, nothing more. A
        silence the servos' bus watchdog saw out has stopped them already: playback ends there."""
        self.gaps += 1
        self.layers_again(t_s)
        held = JointState.at_rest(self.state[0])
        self.state = held.as_array()
        quiet = self.silence(t_s)
        if watchdog_s is not None and quiet >= watchdog_s:
            self.fault(
                f"the goals stopped for {quiet:.2f} s (the host stalled), longer than the servos' bus watchdog "
                f"({watchdog_s:g} s): they stopped by themselves, and playback ends there"
            )
            self.stopping = True
        if not self.stopping:
            try:
                for owner, later in self._back_onto_timeline(t_s, held).items():
                    self.delays[owner] = self.delays.get(owner, 0.0) + later
                return
            except LimitError as err:
                self.fault(f"after a gap in the goals: {err}; the servos hold their last goal")
                self.end_layers("the robot faulted after a gap in the goals")  # the hold is of their sum
                self.stopping = True
        self.timeline.command(t_s, [hold(held.positions_rad, t_s, self.timeline.owner_at(self.last_t))])

    def _back_onto_timeline(self, t_s: float, held: JointState) -> dict[int, float]:
        """The move back after a gap (see :meth:`Timeline.rejoin`). With layers, within what
        they leave the moves, as they fade in again; where the servos stood beyond that (a
        layer's reach took them there), with the whole range, the layers waiting at 0 until
        the robot is back and fading in again from there."""
        timeline = self.timeline
        if not self.layers or self.beside is None:
            return timeline.rejoin(t_s, self.last_t, held)
        generator = timeline.generator
        timeline.generator = self.beside
        try:
            return timeline.rejoin(t_s, self.last_t, held)
        except LimitError:
            pass
        finally:
            timeline.generator = generator
        back = timeline.rejoin(t_s, self.last_t, held)
        self.layers_again(timeline.piece(t_s).end_s)
        return back

    def watchdog_tripped(self) -> bool:
        """Whether the servos' bus watchdog has tripped (read back from the bus): if so, the
        fault that says so. Servos whose watchdog tripped stand still and refuse goals while they
        answer every read, so neither the bus nor the clock can tell otherwise."""
        if self.tripped is None:
            return False
        self.watchdog_read_s = self.last_t
        try:
            joints = self.tripped()
        except BusError as err:
            self.fault(f"reading the bus watchdog back: {err}; the rest of the chain was stopped smoothly", err)
            return False
        if not joints:
            return False
        names = ", ".join(self.names[j] for j in joints[:4]) + (
            f" and {len(joints) - 4} more" if len(joints) > 4 else ""
        )
        self.fault(
            f"the servos' bus watchdog tripped ({names}): they heard no goal for longer than {WATCHDOG_S:g} s "
            "(the line or the servos stalled, though every bus call was answered in the end), stood still since "
            "and refuse goals until it is cleared; playback ends there"
        )
        # they stand still, and so do the goals from the last one on: the timeline ends there (a
        # looping motion rejoined after the gap would otherwise go on for ever, stopping or not)
        self.end_layers("the servos' bus watchdog tripped")
        t_s = self.last_t
        self.timeline.command(t_s, [hold(self.state[0], t_s, self.timeline.owner_at(t_s))])
        self.stopping = True
        return True

    def begin_stop(self, owner: int | None = None) -> bool:
        """The stop to rest from the last goal's position, velocity and acceleration, in place
        of everything the timeline held (its pieces ``owner``'s, by default the move's in
        charge); False where none keeps the limits yet (moving fast close to a position limit:
        the proven motion goes on, and the next cycle asks again)."""
        try:
            ramp = self.timeline.generator.stop(JointState.from_array(self.state))
        except LimitError:
            return False
        owner = self.timeline.owner_at(self.last_t) if owner is None else owner
        self.end_layers("stopped: the robot stopped to rest")  # the ramp is from their sum
        if ramp is None:
            piece = hold(self.state[0], self.last_t, owner)
        else:
            piece = Piece(ramp, self.last_t, self.last_t + ramp.duration_s, owner=owner)
        self.timeline.command(self.last_t, [piece])
        self.stopping = True
        return True

    def goal(self, t_s: float) -> tuple[FloatArray, bool]:
        """The goal for loop time ``t_s`` and whether it is the last. A stop request, a fault, or
        a loop that ends moving starts the stop to rest (see :meth:`begin_stop`)."""
        timeline = self.timeline
        state = timeline.state(t_s)
        # past the end, only a timeline still moving there (a loop played a number of times) needs
        # the stop; one that ends at rest is simply there (its last goal, a cycle before, was not)
        ends_moving = t_s >= timeline.end_s and not at_rest(state)
        if not self.stopping and (self.stop.requested or self.outcome == "fault" or ends_moving):
            if self.stop.requested and self.outcome != "fault":
                self.outcome, self.message = "stopped", self.stop.reason
            if self.begin_stop():
                state = timeline.state(t_s)
        if self.layers:
            state = self._layered(state, t_s)
        self.state = state
        ended = t_s >= timeline.end_s and at_rest(state)
        return self.state[0], ended and (not self.endless or self.stop.requested or self.outcome == "fault")

    def _layered(self, state: FloatArray, t_s: float) -> FloatArray:
        """The timeline's state with every layer added; layers over by ``t_s`` end (each ends at
        rest with nothing to add: a fade out's end, or a one-shot's at zero)."""
        over = [layer for layer in self.layers if t_s >= layer.ends_s]
        if over:
            self.layers = tuple(layer for layer in self.layers if t_s < layer.ends_s)
            self.layers_version += 1
            for layer in over:
                why = "faded out" if layer.fading_out else "played to its end"
                self.layer_endings.append((layer.owner, True, why, layer.ends_s))
        if self.layer_sum is None or self.layer_sum.layers is not self.layers:
            self.layer_sum = LayerSum(self.layers, state.shape[1], reuse=self.layer_sum)  # its table kept
        total = np.array(state)
        self.layer_sum.add_to(total, t_s)
        return total

    def layers_again(self, t_s: float) -> None:
        """After a gap (the robot taken at rest where the last goal was, layers and all): each
        layer fades in again from 0 at ``t_s`` as it first did, from where its curve is then; one
        that was fading out is over."""
        if not self.layers:
            return
        kept = []
        for layer in self.layers:
            if layer.fading_out:
                self.layer_endings.append((layer.owner, True, "faded out (a gap in the goals cut the fade short)", t_s))
            else:
                kept.append(faded_in_again(layer, t_s))
        self.layers = tuple(kept)
        self.layers_version += 1

    def end_layers(self, why: str) -> None:
        """Every layer ends where it is (a stop, a gap, a tripped watchdog: each takes the robot
        from the summed state the last goal had)."""
        if not self.layers:
            return
        for layer in self.layers:
            self.layer_endings.append((layer.owner, False, why, self.last_t))
        self.layers = ()
        self.layers_version += 1

    def take(self, reading: BusState, goal: FloatArray, t_s: float) -> None:
        """A reading taken after ``goal`` was sent: tracking error and hardware errors."""
        self.tracking.take(reading, goal, t_s)
        for j, bits in enumerate(reading.hardware_errors):
            if bits and j not in self.limp:
                message = f"joint {self.names[j]}: {describe_hardware_error(bits)}"
                self.fault(message, ServoError(message, servo_id=-1, bits=bits))
                if bits & TORQUE_OFF_ERRORS:
                    self.limp.add(j)
                    self.to_torque_off.append(j)
        if self.stopping:
            return
        # servos that stopped listening stand still: a lag of a few degrees (read back at most
        # once every WATCHDOG_S), and any lag long enough to be a tracking fault, reads their
        # watchdog back once before anything is blamed on an overload
        lag = self.tracking.lagging(t_s)
        suspect = min(SUSPECT_LAG_RAD, self.tracking.tolerance_rad / 2)
        due = t_s - self.watchdog_read_s >= WATCHDOG_S and float(self.tracking.last_error.max()) >= suspect
        if (lag is not None or due) and self.watchdog_tripped():
            return
        if lag is not None:
            j, seconds = lag
            self.fault(
                f"joint {self.names[j]} lags its goal by {math.degrees(self.tracking.last_error[j]):.1f} deg for "
                f"{seconds:.2f} s (tolerance {math.degrees(self.tracking.tolerance_rad):.0f} deg): "
                "blocked, overloaded or too slow for the motion"
            )


def warm(generator: MoveGenerator, state: JointState) -> None:
    """A stop and a move planned once before the loop: numpy's first calls cost milliseconds."""
    moving = JointState(state.positions_rad, np.full(state.joints, 1e-3), np.zeros(state.joints))
    with contextlib.suppress(LimitError):
        for curve in (generator.stop(moving), generator.move(moving, JointState.at_rest(state.positions_rad))):
            if curve is not None:
                curve.evaluate([0.5 * curve.duration_s])


@dataclass
class Loop:
    """The real-time loop on an open bus: absolute deadlines, goals for the time they go out,
    the runtime guard, pipelined reads, tracking, gaps, the stop, telemetry. ``play`` runs it
    to a motion's end; a live robot runs it until closed, changing its timeline as it goes
    (``on_tick``, called at the start of every cycle with the loop time)."""

    bus: ServoBus
    session: Session
    rate_hz: float
    clock: Clock
    telemetry: Telemetry
    read_every: int = 1
    progress: Callable[[float, LoopStats, float], None] | None = None
    on_tick: Callable[[float], None] | None = None
    watchdog: Callable[[float | None], None] | None = None
    sent: int = 0
    schedule: Schedule | None = None
    recent_rate_hz: float = math.nan  # goals a second over the last RATE_WINDOW_S
    working: bool = False  # a cycle's work is under way (not asleep until the next deadline)
    overload_fault: bool = True  # False: a benchmark that drives the loop past what it keeps

    def run(self) -> None:
        """Until the session is done (the motion's end, or a stop); bus errors end in a fault."""
        bus, session, clock = self.bus, self.session, self.clock
        pipe = bus if isinstance(bus, PipelinedBus) else None
        guard = _Guard(session.limits)
        gap_s = max(2.0 / self.rate_hz, _GAP_MIN_S)
        watchdog_s = WATCHDOG_S if self.watchdog is not None else None
        owed: Cycle | None = None  # a cycle whose reading is on its way
        read_every = self.read_every

        def read(collect: bool) -> BusState | None:
            nonlocal read_every
            try:
                return pipe.collect_state() if collect and pipe is not None else bus.read_state()
            except BusError as err:
                read_every = 0  # keep sending the stop to the servos that still listen
                session.fault(f"{err}; the rest of the chain was stopped smoothly", err)
                return None
            finally:
                session.last_bus = clock.now() - schedule.t0

        def settle(cycle: Cycle, reading: BusState | None) -> None:
            if reading is not None:
                session.take(reading, cycle.goal_rad, cycle.t_s)
            self.telemetry.row(cycle, None if reading is None else reading.positions_rad)

        try:
            with quiet_collector():
                # armed as late as it can be, and the silence from then to the first goal is
                # watched as a gap would be: servos whose watchdog tripped before playback began
                # would stand still through it
                armed = clock.now()
                if self.watchdog is not None:
                    self.watchdog(WATCHDOG_S)
                schedule = self.schedule = Schedule(clock, self.rate_hz)  # its clock starts after the collection
                # the window: when it began, the goals sent and the gaps before it; slow windows in a row
                window_s, window_goals, window_gaps, slow = 0.0, 0, 0, 0
                while True:
                    self.working = False
                    k, deadline = schedule.next()
                    self.working = True
                    began = clock.now()
                    if pipe is not None:
                        pipe.clear_line()  # last cycle's answer first, so the goals go out when planned
                    t = clock.now() - schedule.t0  # goals are for the time they go out, not the tick's
                    gap = session.gap(t) if self.sent else 0.0
                    if gap > gap_s:
                        session.rejoin(t, watchdog_s)
                        guard.rest()
                        # a gap this long may be the line's (the servos heard nothing while every call
                        # was answered late): read their watchdog back, once
                        if gap >= WATCHDOG_S / 2 and session.outcome != "fault":
                            session.watchdog_tripped()
                    if self.on_tick is not None:
                        self.on_tick(t)
                    goal, done = session.goal(t)
                    problem = guard.check(t, goal)
                    if problem is not None:
                        session.fault(f"runtime guard: {problem}; it was not sent")
                        break  # the last goal sent was within the limits; the servos hold it
                    bus.write_goals(goal)  # first: the goals go out as early in the cycle as they can
                    self.sent, session.last_t, session.last_sent = self.sent + 1, t, clock.now() - schedule.t0
                    if self.sent == 1 and watchdog_s is not None and clock.now() - armed >= WATCHDOG_S / 2:
                        session.watchdog_tripped()
                    cycle = Cycle(k, deadline - schedule.t0, session.last_sent, goal, t)
                    reading = bool(read_every) and k % read_every == 0
                    if reading and pipe is not None:  # right behind the goals, before any other work
                        pipe.request_state(velocities=False)  # the player needs positions only
                    if owed is not None:  # the answer to last cycle's read (its bytes taken off the line)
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
                    if self.progress is not None:  # time into the motion itself (0 during the approach)
                        worst = float(np.degrees(session.tracking.worst.max()))
                        self.progress(session.timeline.motion_time(t), schedule.stats, worst)
                    window_goals += 1
                    if t - window_s >= RATE_WINDOW_S:
                        span, window_s = t - window_s, t
                        self.recent_rate_hz = window_goals / span
                        gapped, window_goals, window_gaps = session.gaps - window_gaps, 0, session.gaps
                        short = self.recent_rate_hz < OVERLOAD_SHARE * self.rate_hz
                        slow = slow + 1 if short or gapped >= OVERLOAD_GAPS * span else 0
                        if slow >= OVERLOAD_WINDOWS and self.overload_fault and not session.stopping:
                            session.fault(
                                f"the host cannot keep {self.rate_hz:g} Hz: the loop sent {self.recent_rate_hz:.0f} "
                                f"goals a second, with {gapped / span:.0f} gaps a second in them, for "
                                f"{slow * RATE_WINDOW_S:g} s (another program takes the CPU, or the rate is more than "
                                "this machine keeps); stopped smoothly: ask a lower rate_hz, or give the loop a core "
                                "of its own"
                            )
                    schedule.stats.work.add(clock.now() - began)
                    if done:
                        break
                if owed is not None:
                    settle(owed, read(collect=True))
        except BusError as err:
            session.fault(f"{err}; the servos hold their last goal", err)
        finally:
            self.telemetry.flush()


def play(
    curve: PiecewisePolynomial | JointCurve | Playable,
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
    tracking_tolerance_rad: float = TRACKING_TOLERANCE_RAD,
    tracking_window_s: float = TRACKING_WINDOW_S,
    read_every: int = 1,
    progress: Callable[[float, LoopStats, float], None] | None = None,
    overload_fault: bool = True,
) -> PlayReport:
    """Play a loaded motion, a :class:`~motionkit.curve.JointCurve`, or a bare curve whose
    ``limits`` name its joints, on an open ``bus``; see the module docstring. Each column goes
    to the joint it names (DESIGN.md, invariant 9), and the bus's joints that the motion does
    not name hold where they stand. ``limits``: of the motion's joints (default: its robot's).
    Raises PlayError when playback cannot start (nothing moves); every later problem ends in
    a smooth stop and a report, a loop that cannot keep ``rate_hz`` too (under half of it for
    two seconds; ``overload_fault=False`` lets a benchmark measure past that).

    On a :class:`~motionkit.bus.base.PipelinedBus` the state read is sent right behind the goals
    and its answer taken in the next cycle, after that cycle's goals and read: tracking (and a
    fault it finds) lags by a cycle, but the reply's wire time passes while the host sleeps, and
    the host's own work (parsing, tracking, the log) happens while the line is busy.
    """
    named, limits = _by_name(curve, limits, bus)
    clock = clock or MonotonicClock()
    check_loops(named.curve.periodic, loops)
    if not (math.isfinite(speed) and speed > 0):
        raise PlayError(f"speed must be > 0, got {speed}")
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise PlayError(f"rate_hz must be finite and > 0, got {rate_hz}")
    if read_every < 0:
        raise PlayError(f"read_every must be >= 0 (0: never read), got {read_every}")
    own = named.curve.time_scaled(1.0 / speed) if speed != 1.0 else named.curve
    report = check_limits(own, limits.select(named.joints))
    if not report.ok:
        raise PlayError(f"at speed {speed:g} the motion breaks its limits: {report.violations[0]}; nothing was sent")
    present = read_start(bus, limits)
    motion = JointCurve(own, named.joints).on(bus.robot.names, present)
    start = JointState.at_rest(present)
    telemetry = Telemetry(log, limits.names or (), log_header or [])
    loop = pipeline(bus, limits, start, rate_hz, clock, telemetry, stop or StopRequest(), read_every)
    loop.progress, loop.overload_fault = progress, overload_fault
    loop.session.tracking.tolerance_rad = tracking_tolerance_rad
    loop.session.tracking.window_s = tracking_window_s
    timeline = loop.session.timeline
    try:
        timeline.command(0.0, timeline.into_motion(start, motion, loops, 0.0, owner=1))
    except LimitError as err:
        raise PlayError(f"no approach to the first pose meets the limits: {err}") from None
    warm(timeline.generator, JointState.of(motion, motion.start_s))
    begin(bus, loop)
    loop.run()
    message = end(bus, loop, torque_off_at_end)
    return loop_report(loop, message)


def pipeline(
    bus: ServoBus,
    limits: JointLimits,
    start: JointState,
    rate_hz: float,
    clock: Clock,
    telemetry: Telemetry,
    stop: StopRequest,
    read_every: int,
) -> Loop:
    """The player's pipeline on an open bus, holding ``start``: a move generator, the timeline,
    the session (tracking with the defaults) and the loop; :func:`play` and the live robot's
    loop process both run on it (each warms the generator for what it plays first)."""
    generator = MoveGenerator(limits)
    timeline = Timeline(generator, start)
    session = Session(timeline, limits, stop, TRACKING_TOLERANCE_RAD, TRACKING_WINDOW_S)
    share_reads(bus, READ_SHARE / rate_hz)
    return Loop(bus, session, rate_hz, clock, telemetry, read_every)


def share_reads(bus: ServoBus, budget_s: float) -> None:
    """A bus that reads servo by servo (Protocol 1.0) reads a share of them a cycle, ``budget_s``
    of reading at most (its ``read_budget_s``; every bus of a several-bus robot), unless it was
    given one already."""
    parts: list[Any] = list(getattr(bus, "buses", {}).values()) or [bus]
    for one in parts:
        if getattr(one, "protocol", 2) == 1 and getattr(one, "read_budget_s", 0.0) is None:
            one.read_budget_s = budget_s


def _by_name(
    curve: PiecewisePolynomial | JointCurve | Playable, limits: JointLimits | None, bus: ServoBus
) -> tuple[JointCurve, JointLimits]:
    """The motion with the names of its columns, and the limits of every joint of the bus (in
    its order): the robot's, those of the motion's joints replaced by ``limits`` where given."""
    names = bus.robot.names
    if isinstance(curve, Playable):
        named, limits = curve.named(), limits or curve.limits
    elif isinstance(curve, JointCurve):
        named = curve
    else:
        if limits is None:
            raise PlayError("a bare curve needs JointLimits that name its joints to be played")
        stray = next((n for n in limits.names or () if n not in names), None)
        if stray is not None:
            raise PlayError(
                f"the curve's limits name {stray!r}, which names no joint of the robot ({', '.join(names)}): "
                "a column reaches a servo only by its joint's name"
            )
        named = JointCurve(curve, limits.names or ())
    stray = next((n for n in named.joints if n not in names), None)
    if stray is not None:
        raise PlayError(f"the motion moves joint {stray!r}, which names no joint of the robot ({', '.join(names)})")
    whole = bus.robot.limits()
    if limits is None:
        return named, whole
    if limits.names != named.joints:
        raise PlayError(f"the limits are of joints {limits.names}, the motion's {named.joints}")
    return named, whole.merged(limits)


def read_start(bus: ServoBus, limits: JointLimits) -> FloatArray:
    """Where the robot is; refused (PlayError) with a joint outside its limits."""
    names = limits.names or ()
    present = bus.read_state()
    outside = np.flatnonzero((present.positions_rad < limits.min_rad) | (present.positions_rad > limits.max_rad))
    if outside.size:
        j = int(outside[0])
        raise PlayError(
            f"joint {names[j]} is at {math.degrees(present.positions_rad[j]):.1f} deg, outside its limits "
            f"{math.degrees(limits.min_rad[j]):.0f}..{math.degrees(limits.max_rad[j]):.0f}; move it by hand first"
        )
    return present.positions_rad


def begin(bus: ServoBus, loop: Loop) -> None:
    """Torque on (holding where each servo is), and the bus watchdog for the loop to arm (as it
    starts) where the servos have one."""
    bus.torque(True)
    watchdog = getattr(bus, "arm_watchdog", None)
    if watchdog is not None:
        loop.watchdog = watchdog
        loop.session.tripped = getattr(bus, "tripped_watchdogs", None)


def end(bus: ServoBus, loop: Loop, torque_off: bool) -> str:
    """After the loop: the watchdog cleared, torque off if asked, one round trip so that every
    write before it has reached the servos. The session's message, with what failed here."""
    session = loop.session
    if loop.watchdog is not None and session.outcome != "fault" and loop.sent:
        session.watchdog_tripped()  # once more: an end "completed" never hides servos that stood still
    message = session.message
    if loop.watchdog is not None:
        try:
            loop.watchdog(None)
        except BusError as err:
            message += f"; clearing the bus watchdog failed: {err}"
    if torque_off:
        try:
            bus.torque(False)
        except BusError as err:
            message += f"; torque off failed: {err}"
    # a failure here was already reported, or the chain is gone: nothing more to do
    with contextlib.suppress(BusError):
        bus.read_state()
    return message


def loop_report(loop: Loop, message: str) -> PlayReport:
    """The report of a loop that has ended, with ``message`` saying how."""
    session, schedule = loop.session, loop.schedule
    assert schedule is not None
    rms = session.tracking.rms()
    duration = loop.clock.now() - schedule.t0
    return PlayReport(
        session.outcome,
        message,
        schedule.stats,
        duration,
        loop.sent,
        session.names,
        session.tracking.worst,
        rms,
        session.gaps,
    )


__all__ = ["LimitError", "Loop", "PlayError", "PlayReport", "Session", "StopRequest", "Telemetry", "play", "warm"]
