"""The live robot's loop process stepped a cycle at a time on a fake clock: its own loop side
(``live_server._Server``) and its own planning thread's steps (``_Worker``), on the servo
model, with the script's messages put on a connection that is a list. The loop runs in a
thread of its own that parks at the start of every cycle until the test lets it go on, so
only one of the two ever runs: what happens depends on the commands, the cycles and the
stalls, never on the machine (tests/test_live_machine.py)."""

from __future__ import annotations

import io
import math
import threading
from collections import deque
from pathlib import Path

import numpy as np

import motionkit as mk
from motionkit.bus.sim import SimBus
from motionkit.live_server import _Server
from motionkit.messages import Close, Command, Ended, MoveReport, Reply, SharedLayout, Stop
from motionkit.scheduler import FakeClock

_PARKED_WAIT_S = 60.0  # a cycle that takes longer than this is a hang, said as one
_CLOSE_CYCLES = 3000  # a close takes a stop to rest: longer than this many cycles is a hang


class _Line:
    """The script's end of the connection, as the loop process sees it."""

    def __init__(self) -> None:
        self.inbox: deque[Command] = deque()
        self.replies: list[Reply] = []

    def poll(self, timeout: float = 0.0) -> bool:
        return bool(self.inbox)

    def recv(self) -> Command:
        return self.inbox.popleft()

    def send(self, message: Reply) -> None:
        self.replies.append(message)


class SteppedRobot:
    """A live robot's loop process on the servo model at ``rate_hz``, from rest at zero, that
    runs only as far as :meth:`cycles` lets it. ``goals``: (loop time planned for, goal) of
    every goal written; ``gap_cycles``: the loop times of the cycles that found a gap."""

    def __init__(self, robot_file: Path, rate_hz: float = 100.0) -> None:
        robot = mk.load_robot(robot_file)
        self.limits = robot.limits()
        self.rate_hz = rate_hz
        self.clock = FakeClock()
        self.bus = SimBus(robot, clock=self.clock.now)
        self.bus.__enter__()
        self.line = _Line()
        shared = np.zeros(SharedLayout(self.limits.joints).size)
        self.server = _Server(self.line, shared, self.bus, robot, rate_hz, 1, io.StringIO(), clock=self.clock)  # type: ignore[arg-type]
        self.server.session.tracking.tolerance_rad = math.inf  # the goals are judged, not the model's lag
        self.worker = self.server.worker
        self.worker._loop_asleep = lambda: None  # type: ignore[method-assign]  # the loop is parked: it is asleep
        self.goals: list[tuple[float, np.ndarray]] = []
        self.stall_s = 0.0  # the host stalls this long in the next cycle (its goal goes out late)
        self.late_s = 0.0  # the next write to the bus returns this late
        self.error: BaseException | None = None  # anything raised in the loop's thread
        self._t = 0.0
        self._left = 0
        self._go = threading.Semaphore(0)
        self._parked = threading.Semaphore(0)
        self.done = False
        write = self.bus.write_goals

        def written(goals: np.ndarray) -> None:
            self.goals.append((self._t, np.array(goals)))
            write(goals)
            if self.late_s:
                self.clock.advance(self.late_s)
                self.late_s = 0.0

        self.bus.write_goals = written  # type: ignore[method-assign]
        self.server.loop.on_tick = self._tick
        self._thread = threading.Thread(target=self._run, name="stepped loop", daemon=True)
        self._thread.start()
        self._wait_parked()

    # ------------------------------------------------------------------ the test's side
    def send(self, command: Command) -> None:
        """A message from the script (taken in at the start of the next cycle)."""
        self.line.inbox.append(command)

    def cycles(self, n: int) -> None:
        """Let the loop run ``n`` cycles (fewer if it ends first)."""
        if self.done:
            return
        self._left = n
        self._go.release()
        self._wait_parked()

    def close(self) -> None:
        """Close as the script does, and run the loop to its end (the stop to rest and all)."""
        if not self.done:
            self.send(Close(torque_off=False))
            for _ in range(_CLOSE_CYCLES // 100):
                if self.done:
                    break
                self.cycles(100)
        if not self.done:
            raise AssertionError(f"the robot did not close within {_CLOSE_CYCLES / self.rate_hz:g} s of loop time")
        self._thread.join(_PARKED_WAIT_S)
        self.bus.__exit__()

    @property
    def now(self) -> float:
        return self._t

    # ------------------------------------------------------------------ the loop's side
    def _wait_parked(self) -> None:
        if not self._parked.acquire(timeout=_PARKED_WAIT_S):
            raise AssertionError("the loop did not come back within a minute: it hangs")

    def _run(self) -> None:
        try:
            self._park()
            self.server.play_out()
            self._worker_steps()
        except BaseException as err:  # said to the test, which asserts there was none
            self.error = err
        finally:
            self.done = True
            self._parked.release()

    def _park(self) -> None:
        if self._left <= 0:
            self._parked.release()
            self._go.acquire()

    def _worker_steps(self) -> None:
        """What the planning thread does between two cycles: take the script's messages in,
        settle the plan in flight, plan what is pending, send what the loop had to say."""
        worker = self.worker
        worker._take_in(0.0)
        worker._settle()
        if worker.flight is None and worker.pending:
            worker._plan()
        worker._send_out()

    def _tick(self, t: float) -> None:
        self._t = t
        self._worker_steps()
        self.server.tick(t)
        self.worker._settle()
        self.worker._send_out()
        if self.stall_s:
            self.clock.advance(self.stall_s)
            self.stall_s = 0.0
        self._left -= 1
        self._park()

    # ------------------------------------------------------------------ what it said
    def reports(self) -> list[tuple[int, MoveReport]]:
        """Every move's report so far, as (id, report), in the order they came."""
        return [(m.move_id, m.report) for m in self.line.replies if isinstance(m, Ended)]

    def stop(self, move_id: int) -> None:
        self.send(Stop(move_id))
