"""The live robot's loop process: the player's loop, with the script's commands planned beside it.

Two threads. The loop (the player's :class:`~motionkit.player.Loop`) sends a goal every cycle
and does nothing slow: at the start of each cycle it takes the stops and closes the script
asked for (a stop to rest is one short plan of the move generator), takes a finished plan if it
is still in time (see :mod:`motionkit.planning`), tells what ended, and publishes its state in
shared memory. The other thread talks to the script: it reads its commands (unpickling a long
motion is work too), plans them for a switch time ahead on a copy of the timeline, hands the
plan to the loop, plans again for a later switch time when the loop found it late, and sends
what the loop has to say (so a script that reads nothing cannot hold the loop up on a full
pipe). Every message is a :mod:`motionkit.messages` dataclass.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import queue
import signal
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from multiprocessing import resource_tracker, shared_memory
from multiprocessing.connection import Connection
from pathlib import Path
from typing import IO, Any

import numpy as np

from motionkit import files
from motionkit.bus.base import ServoBus
from motionkit.errors import LimitError, MotionkitError, PlayError
from motionkit.messages import (
    Cancel,
    Close,
    Closed,
    Command,
    Ended,
    Failed,
    Fault,
    Goto,
    LayerChange,
    LayerStart,
    MoveReport,
    Outcome,
    Pause,
    Play,
    Ready,
    Reply,
    Resume,
    Seek,
    SharedLayout,
    SharedState,
    Start,
    Stop,
)
from motionkit.moves import JointState
from motionkit.planning import TARGET_OWNER, NotYet, Plan, Planner, lead_s
from motionkit.player import StopRequest, Telemetry, begin, end, loop_report, pipeline, read_start, warm
from motionkit.profiles.robot import Robot
from motionkit.scheduler import Clock, MonotonicClock, Scheduling, ask_realtime, leave_realtime

# The planning thread holds the interpreter's lock while it plans, and the loop gives the lock up
# at every bus call: each time it waits up to this long to get it back (Python's default is 5 ms,
# a whole cycle at 200 Hz). The planner also plans only while the loop sleeps (_Worker._loop_asleep):
# with both, a burst of 100 queued gotos costs no gap (bench live); with the planner's wait and a
# 0.5 ms interval, one; with a 0.5 ms interval alone, ten.
_SWITCH_INTERVAL_S = 0.00005
_LONGEST_LEAD_S = 1.0  # a plan late again and again is tried this far ahead at most


@contextlib.contextmanager
def _opened(robot: Robot, start: Start) -> Iterator[tuple[ServoBus, str, int, list[str]]]:
    """The bus a live robot plays on, open: the built-in emulated chain, the servo model in real
    time, or a serial port; with its name, how often to read it, and what opening it noted."""
    port = start.port
    if port == "sim":
        from motionkit.bus.sim import SimBus

        with SimBus(robot, clock=time.monotonic) as sim:
            yield sim, "the servo model (real time)", start.read_every or 1, []
        return
    from motionkit.bus.dynamixel.protocol import read_every_for
    from motionkit.bus.multi import opened, per_bus_ports
    from motionkit.emulator import emulated_ports

    with contextlib.ExitStack() as stack:
        ports = per_bus_ports(robot, port)
        if ports is None:
            ports = emulated_ports(robot, stack, [*start.emulator_args, *([] if start.realtime else ["--no-realtime"])])
        bus = stack.enter_context(opened(robot, ports))
        every = start.read_every or max(
            read_every_for(len(robot.bus_indices(b.name)), b.baud, start.rate_hz, b.protocol) for b in robot.buses
        )
        where = ", ".join(f"{name} {path}" if len(ports) > 1 else path for name, path in ports.items())
        yield (
            bus,
            (f"an emulated {robot.name} at {where}" if port is None else where),
            every,
            list(getattr(bus, "notes", [])),
        )


def main(argv: list[str]) -> None:
    """``python -m motionkit.live_server FD MEMORY``: the connection's file descriptor and the
    shared memory's name; the first message on the connection is the :class:`Start`."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the script's: it closes us smoothly
    conn = Connection(int(argv[0]))
    memory = shared_memory.SharedMemory(name=argv[1])
    # the script made it and unlinks it; without this the resource tracker here would too
    resource_tracker.unregister(memory._name, "shared_memory")  # type: ignore[attr-defined]
    try:
        shared = np.ndarray((memory.size // 8,), dtype=np.float64, buffer=memory.buf)
        start = conn.recv()
        if isinstance(start, Start):
            serve(conn, shared, start)
        del shared
    except (EOFError, OSError):
        pass  # the script went away before it said how to start
    finally:
        memory.close()
        conn.close()


def serve(conn: Connection, shared: Any, start: Start) -> None:
    """Open the bus, say ready (or why not), run the loop until closed, report back."""
    try:
        robot = start.robot
        with contextlib.ExitStack() as stack:
            bus, where, every, notes = stack.enter_context(_opened(robot, start))
            log = None  # opened once the bus is: a start refused leaves an old log as it was;
            if start.log is not None:  # written in place, line by line, so it can be followed as the robot plays
                log = stack.enter_context(files.output_target(Path(start.log)).open("w", encoding="utf-8"))
            # this thread runs the loop; the planning thread, started later, leaves real time again
            scheduling = ask_realtime() if start.realtime else Scheduling("SCHED_OTHER", why="turned off")
            server = _Server(conn, shared, bus, robot, start.rate_hz, every, log, start.log_header, scheduling)
            for number in (signal.SIGTERM, signal.SIGHUP):  # a stop asked of the whole group, a closed terminal
                signal.signal(number, lambda number, _frame: server.requests.put(signal.Signals(number).name))
            conn.send(Ready(where, notes, every, str(scheduling)))
            server.run()
    except MotionkitError as err:
        with contextlib.suppress(BrokenPipeError, OSError):
            conn.send(Failed(err))
    except Exception as err:  # a bug: said in one line to the script, not as a traceback here
        with contextlib.suppress(BrokenPipeError, OSError):
            conn.send(Failed(MotionkitError(f"internal error in the live robot's loop: {err!r}")))
        raise


@dataclass
class _Offer:
    """A plan handed to the loop, and the loop's verdict on it (set once, by the loop)."""

    plan: Plan
    batch: list[Command]
    taken: bool = False
    verdict: threading.Event = field(default_factory=threading.Event)
    void: bool = False  # a stop came in after it was planned: it is not to be planned again


class _Server:
    """The loop and what the script asked of it: the loop's side (``tick``, every cycle)."""

    def __init__(
        self,
        conn: Connection,
        shared: Any,
        bus: ServoBus,
        robot: Robot,
        rate_hz: float,
        every: int,
        log: IO[str] | None,
        header: list[str] | None = None,
        scheduling: Scheduling | None = None,
        clock: Clock | None = None,
    ) -> None:
        self.conn, self.shared, self.bus, self.rate_hz = conn, shared, bus, rate_hz
        self.scheduling = "" if scheduling is None else str(scheduling)  # how the OS schedules the loop
        self.limits = robot.limits()
        self.layout = SharedLayout(self.limits.joints)
        self.present = read_start(bus, self.limits)
        self.stop_request = StopRequest()
        header = header or [f"motionkit live robot {robot.name!r} ({robot.path})", f"rate {rate_hz:g} Hz"]
        telemetry = Telemetry(log, self.limits.names or (), header)
        start = JointState.at_rest(self.present)
        clock = MonotonicClock() if clock is None else clock  # a fake one steps the loop in tests
        self.loop = pipeline(bus, self.limits, start, rate_hz, clock, telemetry, self.stop_request, every)
        self.loop.on_tick = self.tick
        self.session = self.loop.session
        self.session.endless = True  # it holds when the timeline ends, until closed
        self.timeline = self.session.timeline  # its move generator is the loop's own: stops and rejoins
        warm(self.timeline.generator, start)
        self.torque_off = False
        self.live: set[int] = set()  # moves the script waits to hear of
        self.began: dict[int, float] = {}  # move id -> loop time it began to move
        self.notes: dict[int, str] = {}
        self.cancelled: set[int] = set()  # moves whose stop ramp is theirs: they end cancelled
        self.pending_stop: int | None = None  # a stop waiting for a ramp that fits
        self.fault_sent = False
        # None: the script is gone; a signal's name: this process was asked to end (put by its
        # handler: a SimpleQueue's put may be called from one)
        self.requests: queue.SimpleQueue[Stop | Close | str | None] = queue.SimpleQueue()
        self.offer: _Offer | None = None  # a plan for the loop to take or turn down
        self.outbox: queue.SimpleQueue[Reply] = queue.SimpleQueue()
        self.finished = threading.Event()
        self.worker = _Worker(self)
        begin(bus, self.loop)

    def run(self) -> None:
        self.worker.start()
        try:
            self.play_out()
        finally:
            self.finished.set()
            self.worker.join(10.0)

    def play_out(self) -> None:
        """The loop until closed, then the end of every move still live and the loop's report."""
        self.loop.run()
        message = end(self.bus, self.loop, self.torque_off)
        t = self.session.last_t
        faulted = self.session.outcome == "fault"
        for owner in sorted(self.live):
            reason = self.session.message if faulted else "the robot was closed"
            self._report(owner, Outcome.FAULT if faulted else Outcome.CANCELLED, reason, t)
        self._fault_out()
        self.outbox.put(Closed(dataclasses.replace(loop_report(self.loop, message), scheduling=self.scheduling)))

    def now(self) -> float | None:
        """Loop time now (None before the loop has started)."""
        schedule = self.loop.schedule
        return None if schedule is None else self.loop.clock.now() - schedule.t0

    # ------------------------------------------------------------------------- each cycle
    def tick(self, t: float) -> None:
        """At the start of a cycle: stops and closes, a finished plan if it is in time, what
        ended, the state published. Nothing here plans a move but the stop to rest."""
        while True:
            try:
                request = self.requests.get_nowait()
            except queue.Empty:
                break
            if request is None:  # the script is gone: stop smoothly and let go
                self.stop_request("the script ended")
            elif isinstance(request, str):  # SIGTERM or SIGHUP: stop smoothly, report, end
                said = f"the loop's process received {request}"
                self.stop_request(said)
                if self.session.outcome != "fault":
                    self.session.outcome, self.session.message = "stopped", said
            elif isinstance(request, Close):
                self.torque_off = request.torque_off
                self.stop_request("closed by the script")
                if self.session.outcome != "fault":
                    self.session.outcome, self.session.message = "stopped", "closed by the script"
            elif self.session.outcome != "fault":
                self._stop_now(request.move_id, t)
        if self.pending_stop is not None:
            self._stop_now(self.pending_stop, t)
        offer, self.offer = self.offer, None
        if offer is not None:
            self._take(offer)
        self._publish()  # first: a script told of a move's end then reads the state it ended in
        self._fault_out()
        self._layers_ended()
        self._completions(self.session.last_t)  # by the last goal sent: the state just published

    def _take(self, offer: _Offer) -> None:
        """Follow a plan if it is still in time (no goal sent at or after its switch time) and
        made on the timeline as it is; say either way."""
        plan, session = offer.plan, self.session
        fresh = plan.version == self.timeline.version and plan.switch_s > session.last_t
        if plan.layers is not None:
            fresh = fresh and plan.layers_version == session.layers_version
        if fresh and session.outcome != "fault" and not self.stop_request.requested:
            if plan.layers is not None:
                session.stopping = False  # a layer moves the robot again: a close stops it (and them)
                session.layers, session.layers_version = plan.layers, session.layers_version + 1
                session.layer_sum = plan.layer_sum
                session.beside = plan.generator
                for layer in plan.layers:
                    self.began.setdefault(layer.owner, plan.switch_s)
                    self.live.add(layer.owner)
                for ending in plan.endings:
                    self._report(ending.move_id, ending.outcome, ending.message, plan.switch_s)
                offer.taken = True
                offer.verdict.set()
                return
            self.timeline.replace(plan.pieces)
            session.stopping, self.pending_stop = False, None
            for ending in plan.endings:
                self._report(ending.move_id, ending.outcome, ending.message, plan.switch_s)
            for owner, note in plan.notes.items():
                self.live.add(owner)
                self.notes[owner] = note
            self.cancelled |= plan.cancelled
            offer.taken = True
        offer.verdict.set()

    def _stop_now(self, move_id: int, t: float) -> None:
        """The smooth stop of everything, owned by the stop's own move; where no stop fits yet,
        asked again next cycle."""
        if not self.session.begin_stop(owner=move_id):
            self.pending_stop = move_id
            return
        self.pending_stop = None
        self._layers_ended()  # the stop ended the layers: each is said as the session said it
        for other in sorted(self.live - {move_id}):
            self._report(other, Outcome.CANCELLED, "stopped", t)
        self.live.add(move_id)
        self.began[move_id], self.notes[move_id] = self.session.last_t, ""

    def _layers_ended(self) -> None:
        endings, self.session.layer_endings = self.session.layer_endings, []
        for owner, completed, why, at in endings:
            self._report(owner, Outcome.COMPLETED if completed else Outcome.CANCELLED, why, at)

    def _completions(self, t: float) -> None:
        """Moves whose last piece had ended by the last goal sent (loop time ``t``): done (the
        hold that follows belongs to nobody). Each move's start is when it began to move."""
        in_charge = self.timeline.owner_at(t)
        ends: dict[int, float] = {}
        firsts: dict[int, float] = {}
        for piece in self.timeline.pieces:
            ends[piece.owner] = max(ends.get(piece.owner, -math.inf), piece.end_s)
            firsts.setdefault(piece.owner, piece.t0_s)
        if in_charge in self.live and in_charge not in self.began:
            self.began[in_charge] = firsts[in_charge]
        for owner in sorted(self.live):
            end_s = ends.get(owner)
            if end_s is None or end_s > t:
                continue
            self.began.setdefault(owner, firsts[owner])
            cancelled = owner in self.cancelled
            outcome = Outcome.CANCELLED if cancelled else Outcome.COMPLETED
            self._report(owner, outcome, "stopped smoothly" if cancelled else "arrived", end_s)
        self.timeline.drop_before(t)

    def _report(self, owner: int, outcome: Outcome, message: str, t: float) -> None:
        """A move's end, at loop time ``t``: its duration is what ran (none if it never began)."""
        if owner == TARGET_OWNER:
            return
        self.live.discard(owner)
        self.cancelled.discard(owner)
        began = self.began.pop(owner, None)
        ran = 0.0 if began is None else max(0.0, t - began)
        notes = [n for n in (self.notes.pop(owner, ""),) if n]
        later = self.session.delays.pop(owner, 0.0)
        if later > 0.0005:
            notes.append(f"{later:.3f} s later than planned: the loop was held up (a gap in the goals), and it went on")
        self.outbox.put(Ended(owner, MoveReport(outcome, message, ran, "; ".join(notes))))

    def _fault_out(self) -> None:
        session = self.session
        if session.outcome != "fault" or self.fault_sent:
            return
        self.fault_sent = True
        self.outbox.put(Fault(session.fault_error or PlayError(session.message)))

    def _publish(self) -> None:
        session = self.session
        joints = self.limits.joints
        measured = session.tracking.measured if session.tracking.measured is not None else np.full(joints, np.nan)
        stats = self.loop.schedule.stats if self.loop.schedule is not None else None
        p, v, a = session.state
        state = SharedState(
            session.last_t,
            p,
            v,
            a,
            measured,
            session.tracking.measured_t,
            self.timeline.motion_time(session.last_t),
            float(session.tracking.worst.max()),
            0 if stats is None else stats.cycles,
            0 if stats is None else stats.missed,
            self.loop.recent_rate_hz,
            time.monotonic(),
            session.gaps,
        )
        self.layout.write(self.shared, state)


class _Worker(threading.Thread):
    """The script's side of the loop process: reads commands, plans them ahead, hands the plans
    to the loop, and sends what the loop has to say."""

    def __init__(self, server: _Server) -> None:
        super().__init__(name="motionkit planner", daemon=True)
        self.server = server
        self.planner = Planner(server.limits)
        warm(self.planner.generator, JointState.at_rest(server.present))
        self.pending: list[Command] = []
        self.flight: _Offer | None = None
        self.plan_s = 0.0  # how long planning has lately taken
        self.lead_s = lead_s(server.rate_hz, 0.0)
        # the switch time of the last plan taken: the next is never before it (a shorter lead
        # after a slow plan would switch in under pieces the last plan had just replaced)
        self.switch_s = -math.inf
        self.gone = False  # the script's end of the pipe is closed

    def run(self) -> None:
        leave_realtime()  # planning is not the cycle's work: it must not take a core from the loop
        server = self.server
        planning = True
        while not (server.finished.is_set() and server.outbox.empty()):
            self._send_out()
            if server.finished.is_set():
                continue
            try:
                self._take_in(0.002 if self.flight is not None else 0.02)
                self._settle()
                if planning and self.flight is None and self.pending:
                    self._plan()
            except Exception as err:  # a bug: the robot stops smoothly, and the script still hears why
                server.session.fault(f"internal error in the live robot's planner: {err!r}")
                planning, self.pending = False, []
        self._send_out()

    def _take_in(self, wait_s: float) -> None:
        if self.gone:
            time.sleep(wait_s)
            return
        try:
            ready = self.server.conn.poll(wait_s)
            while ready:
                self._command(self.server.conn.recv())
                ready = self.server.conn.poll(0.0)
        except (EOFError, OSError):
            self.gone = True
            self.server.requests.put(None)

    def _command(self, message: Command) -> None:
        server = self.server
        if isinstance(message, Close):
            self._none_begin("the robot was closed before it began")
            server.requests.put(message)
        elif isinstance(message, Stop):
            self._none_begin("stopped before it began")
            self.planner.paused = None  # the stop ends a paused motion too (its report says so)
            server.requests.put(message)
        elif isinstance(message, Cancel) and self._drop(message.move_id):
            self._never_began(message.move_id, "cancelled before it began")
        else:
            self.pending.append(message)

    def _none_begin(self, why: str) -> None:
        """Everything still to be planned ends before it began, a plan in flight too."""
        batch = self.pending + (self.flight.batch if self.flight is not None else [])
        for command in batch:
            if isinstance(command, Goto | Play | Pause | Resume | Seek):
                self._never_began(command.move_id, why)
            elif isinstance(command, LayerStart):
                self._never_began(command.layer_id, why)
            elif isinstance(command, LayerChange):
                self._never_began(command.change_id, why)
        self.pending = []
        if self.flight is not None:
            self.flight.void = True

    def _drop(self, move_id: int) -> bool:
        """Take a move that is not planned yet out of the pending commands; whether it was there."""
        kept = [c for c in self.pending if not (isinstance(c, Goto | Play) and c.move_id == move_id)]
        dropped = len(kept) < len(self.pending)
        self.pending = kept
        return dropped

    def _never_began(self, move_id: int, message: str) -> None:
        self.server.outbox.put(Ended(move_id, MoveReport(Outcome.CANCELLED, message, 0.0)))

    def _settle(self) -> None:
        """The loop's verdict on the plan in flight: taken (its commands are the queue's now),
        or too late (planned again, further ahead), or void (a stop came in)."""
        flight = self.flight
        if flight is None or not flight.verdict.is_set():
            return
        self.flight = None
        if flight.taken:
            self.switch_s = flight.plan.switch_s
            self.planner.commands = flight.plan.commands
            self.planner.paused = flight.plan.paused
            self.lead_s = lead_s(self.server.rate_hz, self.plan_s)
        elif not flight.void:
            self.pending = flight.batch + self.pending
            self.lead_s = min(2.0 * self.lead_s, _LONGEST_LEAD_S)

    def _plan(self) -> None:
        server = self.server
        now = server.now()
        if now is None:
            return  # the loop has not started yet
        if server.session.outcome == "fault":
            self.pending = []  # the script hears of the fault from its next call
            return
        layered = [isinstance(c, LayerStart | LayerChange) for c in self.pending]
        cut = 1 if layered[0] else (layered.index(True) if True in layered else len(layered))
        batch, self.pending = self.pending[:cut], self.pending[cut:]  # a layer's command is planned alone
        began = time.monotonic()
        try:
            if layered[0]:
                plan = self._plan_layer(batch[0], max(now + self.lead_s, self.switch_s))
                if plan is None:
                    return
            else:
                self.planner.beside(server.session.layers)
                self.planner.loop_t0 = server.loop.schedule.t0 if server.loop.schedule is not None else 0.0
                switch = max(now + self.lead_s, self.switch_s)
                plan = self.planner.plan(server.timeline, batch, switch, between=self._loop_asleep)
        except NotYet:
            self.pending = batch + self.pending
            self.lead_s = min(2.0 * self.lead_s, _LONGEST_LEAD_S)
            return
        took = time.monotonic() - began
        self.plan_s = took if self.plan_s == 0.0 else max(took, 0.8 * self.plan_s + 0.2 * took)
        self.flight = _Offer(plan, batch)
        server.offer = self.flight

    def _plan_layer(self, command: Command, switch_s: float) -> Plan | None:
        """A layer's command planned (None: refused, or its layer is over: said to the script)."""
        assert isinstance(command, LayerStart | LayerChange)
        session = self.server.session
        layers, version = session.layers, session.layers_version  # read as one: a tuple replaced whole
        try:
            return self.planner.plan_layer(self.server.timeline, layers, version, command, switch_s)
        except KeyError:  # over already: its report is on its way (or has gone)
            assert isinstance(command, LayerChange)
            self._never_began(command.change_id, "the layer is over")
            return None
        except LimitError as err:
            said = command.layer_id if isinstance(command, LayerStart) else command.change_id
            self.server.outbox.put(Ended(said, MoveReport(Outcome.REFUSED, str(err), 0.0)))
            return None

    def _loop_asleep(self) -> None:
        """Wait (a period at most) while a cycle's work is under way: planning then would make
        the loop wait for the interpreter's lock each time it gives it up (each bus call)."""
        loop, until = self.server.loop, time.monotonic() + 1.0 / self.server.rate_hz
        while loop.working and time.monotonic() < until and not self.server.finished.is_set():
            time.sleep(0.0002)

    def _send_out(self) -> None:
        while True:
            try:
                message = self.server.outbox.get_nowait()
            except queue.Empty:
                return
            with contextlib.suppress(BrokenPipeError, OSError):
                self.server.conn.send(message)


__all__ = ["main", "serve"]

if __name__ == "__main__":
    sys.setswitchinterval(_SWITCH_INTERVAL_S)
    main(sys.argv[1:])
