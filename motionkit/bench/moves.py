"""``motionkit bench moves``: the move generator beside Ruckig alone, on the same random states.

Ruckig (the generator's engine) is the reference: its own plan time, and its time-optimal move
duration for the same start and target. Ours adds the exact conversion into a
PiecewisePolynomial, the position-limit check, and (where Ruckig's own move would leave a
joint's range) a stop first. Durations are compared where Ruckig's own move keeps the range:
both then aim for the shortest move within the same limits.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

import numpy as np
from ruckig import ControlInterface, InputParameter, Ruckig, Synchronization, Trajectory

from motionkit.bench.report import microseconds, table, verdict
from motionkit.errors import LimitError
from motionkit.limits import JointLimits
from motionkit.moves import JointState, MoveGenerator, cubic_position_range, to_curve

PLAN_TARGET_S = 1e-3  # one plan for the robot's joints (18 on the hexapod)
RATIO_TARGET = 1.05  # duration against Ruckig's time-optimal one


@dataclass(frozen=True)
class MoveRow:
    """One kind of move, planned ``plans`` times from random states."""

    workload: str
    plans: int
    plan_p50_s: float
    plan_p99_s: float
    reference_p50_s: float
    ratio_p50: float
    ratio_max: float
    compared: int  # plans whose Ruckig move kept the position limits (the ratio is over these)
    braked: int  # plans that stopped first, Ruckig's own move leaving a joint's range
    refused: int  # plans refused (no move keeps the position limits from that state)

    @property
    def passed(self) -> bool:
        """Whether planning met its target (1 ms p99) and durations theirs (1.05 x Ruckig's)."""
        return self.plan_p99_s <= PLAN_TARGET_S and (self.compared == 0 or self.ratio_max <= RATIO_TARGET)


class _Reference:
    """Ruckig alone, with the limits the generator gives it."""

    def __init__(self, generator: MoveGenerator) -> None:
        joints = generator.limits.joints
        self.otg, self.input, self.trajectory = Ruckig(joints), InputParameter(joints), Trajectory(joints)
        self.generator = generator
        # the generator's own buffers hold the limits it hands Ruckig (its margin included)
        ours = generator.ruckig_input
        self.input.max_velocity = ours.max_velocity
        self.input.max_acceleration = ours.max_acceleration
        self.input.max_jerk = ours.max_jerk

    def plan(self, start: JointState, target: JointState | None) -> tuple[float, float, bool]:
        """Seconds to plan, the move's duration, and whether it keeps the position limits;
        ``target`` None: a stop to rest."""
        inp = self.input
        inp.max_jerk = self.generator.ruckig_input.max_jerk  # as the generator chose for this start
        inp.current_position = start.positions_rad.tolist()
        inp.current_velocity = start.velocities_rad_s.tolist()
        inp.current_acceleration = start.accelerations_rad_s2.tolist()
        if target is None:
            inp.control_interface, inp.synchronization = ControlInterface.Velocity, Synchronization.No
            zeros = [0.0] * start.joints
            inp.target_velocity, inp.target_acceleration = zeros, zeros
        else:
            inp.control_interface, inp.synchronization = ControlInterface.Position, Synchronization.Time
            inp.target_position = target.positions_rad.tolist()
            inp.target_velocity = target.velocities_rad_s.tolist()
            inp.target_acceleration = target.accelerations_rad_s2.tolist()
        began = time.perf_counter()
        self.otg.calculate(inp, self.trajectory)
        took = time.perf_counter() - began
        end = JointState.at_rest(self.trajectory.at_time(self.trajectory.duration)[0]) if target is None else target
        low, high = cubic_position_range(to_curve(self.trajectory, end))
        limits = self.generator.limits
        keeps = bool(np.all(low >= limits.min_rad - 1e-9) and np.all(high <= limits.max_rad + 1e-9))
        return took, float(self.trajectory.duration), keeps


def _state_on_a_move(generator: MoveGenerator, rng: np.random.Generator) -> JointState:
    """A state a proven motion can be in: along a move from a random pose to a random corner of
    the range, so at full speed, braking, or heading for a limit."""
    limits = generator.limits
    a = JointState.at_rest(rng.uniform(limits.min_rad, limits.max_rad))
    corner = np.where(rng.random(limits.joints) < 0.5, limits.min_rad, limits.max_rad)
    curve = generator.move(a, JointState.at_rest(corner))
    assert curve is not None
    return JointState.of(curve, float(rng.uniform(curve.start_s, curve.end_s)))


def _targets(limits: JointLimits, rng: np.random.Generator, moving: bool) -> JointState:
    p = rng.uniform(limits.min_rad * 0.8, limits.max_rad * 0.8)
    if not moving:
        return JointState.at_rest(p)
    v = np.where(p > 0, -1.0, 1.0) * rng.uniform(0, 0.6, limits.joints) * limits.max_velocity_rad_s
    return JointState(p, v, np.zeros(limits.joints))


def move_rows(limits: JointLimits, plans: int = 500, seed: int = 0) -> list[MoveRow]:
    """Each kind of move ``plans`` times from random states, ours beside Ruckig alone."""
    generator = MoveGenerator(limits)
    reference = _Reference(generator)
    rng = np.random.default_rng(seed)
    kinds: list[tuple[str, bool, bool | None]] = [  # name, start moving, target moving (None: a stop)
        ("rest to rest", False, False),
        ("moving to rest", True, False),
        ("moving to moving (a blend)", True, True),
        ("stop to rest", True, None),
    ]
    rows = []
    for name, start_moving, target_moving in kinds:
        ours, theirs, ratios = [], [], []
        braked = refused = 0
        for _ in range(plans):
            start = _state_on_a_move(generator, rng) if start_moving else _targets(limits, rng, False)
            target = None if target_moving is None else _targets(limits, rng, target_moving)
            began = time.perf_counter()
            try:
                curve = generator.stop(start) if target is None else generator.move(start, target)
            except LimitError:
                refused += 1
                continue
            ours.append(time.perf_counter() - began)
            took, duration, keeps = reference.plan(start, target)
            theirs.append(took)
            if curve is None:
                continue
            if keeps and duration > 0:
                ratios.append(curve.duration_s / duration)
            elif not keeps:
                braked += 1
        rows.append(
            MoveRow(
                workload=name,
                plans=len(ours),
                plan_p50_s=statistics.median(ours),
                plan_p99_s=float(np.percentile(ours, 99)),
                reference_p50_s=statistics.median(theirs),
                ratio_p50=statistics.median(ratios) if ratios else float("nan"),
                ratio_max=max(ratios, default=float("nan")),
                compared=len(ratios),
                braked=braked,
                refused=refused,
            )
        )
    return rows


def render_moves(rows: list[MoveRow], joints: int) -> str:
    """A plain-text table of the rows, and what the targets are."""
    head = (
        "move",
        "plans",
        "ours p50",
        "p99",
        "ruckig p50",
        "duration/ruckig p50",
        "max",
        "braked",
        "refused",
        "result",
    )
    cells = [
        (
            r.workload,
            r.plans,
            microseconds(r.plan_p50_s),
            microseconds(r.plan_p99_s),
            microseconds(r.reference_p50_s),
            f"{r.ratio_p50:.4f}",
            f"{r.ratio_max:.4f}",
            r.braked,
            r.refused,
            verdict(r.passed),
        )
        for r in rows
    ]
    note = (
        f"targets: one plan for {joints} joints within {PLAN_TARGET_S * 1e3:g} ms (p99); duration within "
        f"{RATIO_TARGET:g} x Ruckig's where its own move keeps the position limits ('braked': it would not, "
        "and ours stops first)"
    )
    return table(head, cells, align="lrrrrrrrrl", notes=[note])


__all__ = ["MoveRow", "move_rows", "render_moves"]
