"""A live robot's loop without real time: the player's pipeline on the servo model and a fake
clock, with a script of commands planned and taken as the live robot's planning thread and loop
do (tests/test_layers.py, tests/test_pause.py)."""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import motionkit as mk
from motionkit.bus.sim import SimBus
from motionkit.errors import LimitError
from motionkit.messages import LayerChange, LayerStart, Outcome
from motionkit.moves import JointState
from motionkit.planning import Ending, NotYet, Planner
from motionkit.player import StopRequest, Telemetry, begin, end, pipeline
from motionkit.scheduler import FakeClock
from tests.judge import log_rows


@dataclass(frozen=True)
class Stall:
    """In a script: the host stalls this long (the loop's next cycle finds a gap in its goals)."""

    seconds: float


@dataclass
class Run:
    """What a scripted run sent and said: the goals' loop times and angles (as logged), the
    progress (time into the motion) at each cycle, and every ending the plans and layers gave."""

    t_s: np.ndarray
    goals_rad: np.ndarray
    limits: mk.JointLimits
    progress: list[tuple[float, float]] = field(default_factory=list)
    endings: list[Ending] = field(default_factory=list)
    outcome: str = ""  # how the session ended, and its message
    message: str = ""
    layer_endings: list[tuple[int, bool, str, float]] = field(default_factory=list)


def run_script(
    robot_file: Path,
    script: dict[float, object],
    until_s: float,
    rate_hz: float = 100.0,
    stop_at: float | None = None,
    tracking: bool = True,
) -> Run:
    """The robot's loop at ``rate_hz`` from rest at 0 until ``until_s`` (or a stop at
    ``stop_at``); ``script`` maps loop times to commands (or lists of them, planned as one
    batch), each planned at the first cycle past its time for a switch half a cycle on, and
    taken at once (``tracking``: the servo model's lag watched, as the player does; a test of
    the goals alone leaves it out); a layer's command the planner refuses ends refused, as the live robot's does,
    and a plan that finds no stop that fits yet is made again a cycle later."""
    robot = mk.load_robot(robot_file)
    limits = robot.limits()
    clock = FakeClock()
    log = io.StringIO()
    stop = StopRequest()
    joints = len(robot.names)
    run = Run(np.zeros(0), np.zeros((0, joints)), limits)
    with SimBus(robot, clock=clock.now) as bus:
        loop = pipeline(
            bus, limits, JointState.at_rest(np.zeros(joints)), rate_hz, clock, Telemetry(log, robot.names, []), stop, 1
        )
        session = loop.session
        session.endless = True
        if not tracking:
            session.tracking.tolerance_rad = math.inf
        planner = Planner(limits)
        due = sorted(script.items(), key=lambda kv: kv[0])

        def tick(t: float) -> None:
            run.layer_endings.extend(session.layer_endings)
            session.layer_endings = []
            session.timeline.drop_before(session.last_t)  # as the live robot's loop forgets what ran
            run.progress.append((session.last_t, session.timeline.motion_time(session.last_t)))
            while due and t >= due[0][0]:
                _, command = due.pop(0)
                if isinstance(command, Stall):
                    clock.advance(command.seconds)
                    continue
                switch = session.last_t + 0.5 / rate_hz
                if session.stopping:
                    continue
                if isinstance(command, LayerStart | LayerChange):
                    try:
                        plan = planner.plan_layer(
                            session.timeline, session.layers, session.layers_version, command, switch
                        )
                    except KeyError:
                        continue  # the layer is over
                    except LimitError as err:
                        said = command.layer_id if isinstance(command, LayerStart) else command.change_id
                        run.endings.append(Ending(said, Outcome.REFUSED, str(err)))
                        continue
                    assert plan.layers is not None
                    session.layers, session.layers_version = plan.layers, session.layers_version + 1
                    session.layer_sum, session.beside = plan.layer_sum, plan.generator
                else:
                    planner.beside(session.layers)
                    batch = list(command) if isinstance(command, list) else [command]
                    try:
                        plan = planner.plan(session.timeline, batch, switch)
                    except NotYet:
                        due.insert(0, (t, command))  # again next cycle
                        break
                    session.timeline.replace(plan.pieces)
                planner.commands, planner.paused = plan.commands, plan.paused
                run.endings.extend(plan.endings)
            if stop_at is not None and t >= stop_at and not stop.requested:
                stop("test")
            if t >= until_s and not stop.requested:
                stop("the end")

        loop.on_tick = tick
        begin(bus, loop)
        loop.run()
        end(bus, loop, False)
        run.layer_endings.extend(session.layer_endings)
        run.outcome, run.message = session.outcome, session.message
    rows = log_rows(log.getvalue())
    data = np.array(rows, dtype=np.float64)
    run.t_s, run.goals_rad = data[:, -1], np.radians(data[:, 3 : 3 + joints])  # by their planned times
    return run


def keeps_limits(
    run: Run | mk.JointLimits, rate_hz: float = 100.0, t_s: np.ndarray | None = None, goals: np.ndarray | None = None
) -> bool:
    """Whether consecutive goals (of ``run``, or those given, for a run's limits or the limits
    given) keep every velocity and acceleration limit by their planned times (to the log's
    rounding); across a gap in the goals (longer than two periods and 10 ms, as the player tells
    one) the servos stood at the last goal, so the three goals around it are not an acceleration."""
    limits = run if isinstance(run, mk.JointLimits) else run.limits
    if t_s is None or goals is None:
        assert isinstance(run, Run)
        t_s, goals = run.t_s, run.goals_rad
    # two cycles at one loop time (a late cycle, then the next at once, on a clock that moved
    # not at all between them) send one goal twice: judged once
    again = np.flatnonzero(np.diff(t_s) <= 1e-9) + 1
    if again.size and not np.allclose(goals[again], goals[again - 1], rtol=0.0, atol=1e-12):
        return False
    t, goals = np.delete(t_s, again), np.delete(goals, again, axis=0)
    dt = np.diff(t)
    v = np.diff(goals, axis=0) / dt[:, None]
    a = np.diff(v, axis=0) / (0.5 * (t[2:] - t[:-2]))[:, None]
    gap = dt > max(2.0 / rate_hz, 0.010) * 1.001
    steady = ~(gap[1:] | gap[:-1])
    rounding = 2 * np.radians(5e-4) * rate_hz  # the log's rounding of angles
    return bool(
        np.all(np.abs(v) <= limits.max_velocity_rad_s * (1 + 1e-6) + rounding)
        and np.all(np.abs(a[steady]) <= limits.max_acceleration_rad_s2 * (1 + 1e-6) + 2 * rounding * rate_hz)
    )
