"""``motionkit bench retime``: ``fit_to_limits`` beside uniform scaling, the velocity lower
bound and TOPP-RA's time-optimal parameterisation of the same path, on the same random motions.

The workload: 5-11 keyframes, 2-6 joints, velocity limits 0.5-2 rad/s and acceleration limits
1-5 rad/s^2 per joint, ``method="clamped"`` (from rest to rest). The reference is TOPP-RA
(``toppra``, the bench extra) on the same clamped spline path, interpolation discretisation,
800 steps: the time-optimal duration of that path, measured in the same run. Without toppra the
table has the other columns only. The second part times one retiming of 60 keyframes x 18
joints (the hexapod's limits, jerk included) beside uniform scaling's exact check of the same
motion.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

import numpy as np

from motionkit.bench.report import table, verdict
from motionkit.limits import JointLimits, check_limits
from motionkit.retime import fit_to_limits

RATIO_TARGET, WORST_TARGET = 1.10, 1.15  # our duration against TOPP-RA's optimum: median, worst
TIME_TARGET_S = 0.5  # one retiming of 60 keyframes x 18 joints


@dataclass(frozen=True)
class RetimeRow:
    """One random motion: our duration, uniform scaling's, the lower bound and TOPP-RA's."""

    keyframes: int
    joints: int
    ours_s: float
    uniform_s: float
    lower_bound_s: float
    optimum_s: float | None
    along_path: bool  # whether the result is the path on a new timing (else new keyframe times)

    @property
    def ratio(self) -> float | None:
        """Our duration over TOPP-RA's optimum."""
        return None if self.optimum_s is None else self.ours_s / self.optimum_s


def workload(seed: int) -> tuple[np.ndarray, np.ndarray, JointLimits]:
    """One random motion of the workload: times, poses, limits."""
    rng = np.random.default_rng(seed)
    n, joints = int(rng.integers(5, 12)), int(rng.integers(2, 7))
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 1.0, n - 1))])
    poses = rng.uniform(-1.0, 1.0, (n, joints))
    limits = JointLimits(
        np.full(joints, -10.0), np.full(joints, 10.0), rng.uniform(0.5, 2.0, joints), rng.uniform(1.0, 5.0, joints)
    )
    return times, poses, limits


def toppra_optimum(times: np.ndarray, poses: np.ndarray, limits: JointLimits) -> float | None:
    """TOPP-RA's time-optimal duration of the clamped spline path; None without toppra."""
    try:
        import toppra
        import toppra.algorithm as algorithm
        import toppra.constraint as constraint
    except ImportError:
        return None
    toppra.setup_logging("WARNING")
    v, a = limits.max_velocity_rad_s, limits.max_acceleration_rad_s2
    problem = algorithm.TOPPRA(
        [
            constraint.JointVelocityConstraint(np.vstack([-v, v]).T),
            constraint.JointAccelerationConstraint(
                np.vstack([-a, a]).T, discretization_scheme=constraint.DiscretizationType.Interpolation
            ),
        ],
        toppra.SplineInterpolator(times, poses, bc_type="clamped"),
        gridpoints=np.linspace(0.0, float(times[-1]), 801),
        parametrizer="ParametrizeConstAccel",
    )
    return float(problem.compute_trajectory(0, 0).duration)


def retime_rows(motions: int, seed: int) -> list[RetimeRow]:
    """``motions`` random motions from ``seed``, each retimed and measured against the references."""
    rows = []
    for k in range(motions):
        times, poses, limits = workload(seed + k)
        result = fit_to_limits(times, poses, limits, "clamped")
        rows.append(
            RetimeRow(
                times.size,
                limits.joints,
                result.duration_s,
                result.uniform_duration_s,
                result.lower_bound_s,
                toppra_optimum(times, poses, limits),
                result.timing is not None,
            )
        )
    return rows


def render_retime(rows: list[RetimeRow]) -> str:
    """A plain-text table of the rows, the ratios' median and worst, and the verdict."""
    head = ("keyframes", "joints", "ours s", "uniform s", "bound s", "TOPP-RA s", "ratio", "how")
    cells = [
        (
            r.keyframes,
            r.joints,
            f"{r.ours_s:.3f}",
            f"{r.uniform_s:.3f}",
            f"{r.lower_bound_s:.3f}",
            "-" if r.optimum_s is None else f"{r.optimum_s:.3f}",
            "-" if r.ratio is None else f"{r.ratio:.3f}",
            "path on a new timing" if r.along_path else "keyframes at new times",
        )
        for r in rows
    ]
    ratios = [r.ratio for r in rows if r.ratio is not None]
    uniform = [r.ours_s / r.uniform_s for r in rows]
    notes = [f"ours / uniform scaling: median {statistics.median(uniform):.3f}, worst {max(uniform):.3f}"]
    if ratios:
        median, worst = statistics.median(ratios), max(ratios)
        notes.append(
            f"ours / TOPP-RA's optimum: median {median:.3f}, worst {worst:.3f} "
            f"(target <= {RATIO_TARGET:g}, worst <= {WORST_TARGET:g}: {verdict(retime_met(rows))})"
        )
    else:
        notes.append("TOPP-RA's optimum: toppra is not installed (pip install toppra, or the test extra)")
    return table(head, cells, align="rrrrrrrl", notes=notes)


def retime_met(rows: list[RetimeRow]) -> bool:
    """Whether the ratios to TOPP-RA met their targets (True without toppra: nothing to judge)."""
    ratios = [r.ratio for r in rows if r.ratio is not None]
    return not ratios or (statistics.median(ratios) <= RATIO_TARGET and max(ratios) <= WORST_TARGET)


def big_motion(limits: JointLimits, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """60 keyframes of 18 joints: a long gait-like motion within the limits' reach."""
    rng = np.random.default_rng(seed)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.1, 0.3, 59))])
    return times, rng.uniform(-0.25, 0.25, (60, limits.joints))


def time_big(limits: JointLimits, repeat: int = 3) -> tuple[float, float, float]:
    """One retiming of :func:`big_motion` (the best of ``repeat``), the exact check of its result
    (the reference: the work any proof of that motion costs), and the duration found."""
    times, poses = big_motion(limits)
    period = float(times[-1] - times[0]) + 0.2
    ours, reference, duration = [], [], 0.0
    for _ in range(repeat):
        start = time.perf_counter()
        result = fit_to_limits(times, poses, limits, "natural", True, period)
        ours.append(time.perf_counter() - start)
        start = time.perf_counter()
        check_limits(result.curve, limits)
        reference.append(time.perf_counter() - start)
        duration = result.duration_s
    return min(ours), min(reference), duration
