"""A live robot's loop without real time: the player's pipeline on the servo model and a fake
clock, with a script of commands planned and taken as the live robot's planning thread and loop
do (tests/test_layers.py, tests/test_pause.py)."""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import motionkit as mk
from motionkit.bus.sim import SimBus
from motionkit.messages import LayerChange, LayerStart
from motionkit.moves import JointState
from motionkit.planning import Ending, Planner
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
    layer_endings: list[tuple[int, bool, str, float]] = field(default_factory=list)


def run_script(
    robot_file: Path, script: dict[float, object], until_s: float, rate_hz: float = 100.0, stop_at: float | None = None
) -> Run:
    """The robot's loop at ``rate_hz`` from rest at 0 until ``until_s`` (or a stop at
    ``stop_at``); ``script`` maps loop times to commands, each planned at the first cycle past its
    time for a switch half a cycle on, and taken at once."""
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
                if isinstance(command, LayerStart | LayerChange):
                    plan = planner.plan_layer(session.timeline, session.layers, session.layers_version, command, switch)
                    assert plan.layers is not None
                    session.layers, session.layers_version = plan.layers, session.layers_version + 1
                    session.beside = plan.generator
                else:
                    planner.beside(session.layers)
                    plan = planner.plan(session.timeline, [command], switch)  # type: ignore[list-item]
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
    rows = log_rows(log.getvalue())
    data = np.array(rows, dtype=np.float64)
    run.t_s, run.goals_rad = data[:, 1], np.radians(data[:, 3 : 3 + joints])
    return run


def keeps_limits(
    run: Run, rate_hz: float = 100.0, t_s: np.ndarray | None = None, goals: np.ndarray | None = None
) -> bool:
    """Whether consecutive goals (of ``run``, or those given) keep every velocity and
    acceleration limit (to the log's rounding)."""
    limits = run.limits
    t = run.t_s if t_s is None else t_s
    goals = run.goals_rad if goals is None else goals
    v = np.diff(goals, axis=0) / np.diff(t)[:, None]
    a = np.diff(v, axis=0) / (0.5 * (t[2:] - t[:-2]))[:, None]
    rounding = 2 * np.radians(5e-4) * rate_hz  # the log's rounding of angles
    return bool(
        np.all(np.abs(v) <= limits.max_velocity_rad_s * (1 + 1e-6) + rounding)
        and np.all(np.abs(a) <= limits.max_acceleration_rad_s2 * (1 + 1e-6) + 2 * rounding * rate_hz)
    )
