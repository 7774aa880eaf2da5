"""``motionkit bench engine``: fitting, sampling, streaming and the exact check of a 60 s,
18-joint gait, beside scipy (a test extra; without it the scipy rows say so) and a dense sample.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from motionkit.bench.report import format_time, table, verdict
from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.families import interpolate
from motionkit.limits import JointLimits, check_limits
from motionkit.stream import sample, stream

if TYPE_CHECKING:
    pass


JOINTS = 18
KEYFRAMES = 61  # the 61st closes the loop
DURATION_S = 60.0
RATE_HZ = 1000.0


@dataclass(frozen=True)
class Row:
    """One measured workload beside its reference."""

    name: str
    ours_s: float
    reference_name: str
    reference_s: float | None
    target: str
    passed: bool | None

    @property
    def ratio(self) -> float | None:
        """Ours over the reference (None where there is no reference)."""
        return None if self.reference_s is None else self.ours_s / self.reference_s


WARM_UP_S = 0.2  # a machine that sat idle runs the next tenth of a second at half speed, or slower


def best_of(work: Callable[[], object], repeat: int) -> float:
    """Median of ``repeat`` timings after warming up (the work run again until ``WARM_UP_S``
    have gone by, once at least: a virtual machine back from idle ran a cycle at 48 us, then at
    28 us, the same work a few runs later), seconds."""
    began = time.perf_counter()
    work()
    while time.perf_counter() - began < WARM_UP_S:
        work()
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        work()
        runs.append(time.perf_counter() - start)
    return statistics.median(runs)


def gait_keyframes(seed: int = 0) -> tuple[FloatArray, FloatArray]:
    """The workload: 18 joints, 61 keyframes over 60 s, the last repeating the first."""
    rng = np.random.default_rng(seed)
    times = np.linspace(0.0, DURATION_S, KEYFRAMES)
    poses = rng.uniform(-0.8, 0.8, (KEYFRAMES, JOINTS))
    poses[-1] = poses[0]
    return times, poses


def _scipy() -> Any:
    try:
        from scipy.interpolate import CubicSpline
    except ImportError:
        return None
    return CubicSpline


def engine_rows(repeat: int = 7, stream_points: int = 200_000) -> list[Row]:
    """Measure the engine's workloads; see the module docstring."""
    times, poses = gait_keyframes()
    t = np.arange(round(DURATION_S * RATE_HZ) + 1) / RATE_HZ
    cubic_spline = _scipy()
    rows = []

    def ours_pva() -> object:
        curve = interpolate(times, poses, "natural", periodic=True)
        return sample(curve, RATE_HZ)

    def ours_p() -> object:
        return interpolate(times, poses, "natural", periodic=True)(t)

    def scipy_pva() -> object:
        spline = cubic_spline(times, poses, bc_type="periodic")
        return spline(t), spline(t, 1), spline(t, 2)

    def scipy_p() -> object:
        return cubic_spline(times, poses, bc_type="periodic")(t)

    for name, ours, theirs, limit in (
        ("fit + p,v,a at 1 kHz (60,001 x 18)", ours_pva, scipy_pva, 0.5),
        ("fit + positions at 1 kHz", ours_p, scipy_p, 1.0),
    ):
        ours_s = best_of(ours, repeat)
        ref_s = best_of(theirs, repeat) if cubic_spline else None
        passed = None if ref_s is None else ours_s / ref_s <= limit
        rows.append(Row(name, ours_s, "scipy CubicSpline", ref_s, f"ratio <= {limit}", passed))

    curve = interpolate(times, poses, "natural", periodic=True)
    loops = max(1, stream_points // int(DURATION_S * RATE_HZ))

    def drain() -> int:
        count = 0
        for _ in stream(curve, RATE_HZ, loops=loops):
            count += 1
        return count

    count = drain()
    per_point = best_of(drain, max(1, repeat // 3)) / count
    ref_point = None
    if cubic_spline:
        spline = cubic_spline(times, poses, bc_type="periodic")
        singles = t[:2000]

        def scipy_single() -> None:
            for tk in singles.tolist():
                spline(tk), spline(tk, 1), spline(tk, 2)

        ref_point = best_of(scipy_single, max(1, repeat // 3)) / singles.size
    rows.append(
        Row(
            "one setpoint from stream (p,v,a)",
            per_point,
            "scipy p,v,a at one time",
            ref_point,
            "<= 5 us",
            per_point <= 5e-6,
        )
    )

    check_curve, limits = _limit_workload()
    check_s = best_of(lambda: check_limits(check_curve, limits), repeat)
    sampled_s = best_of(lambda: _sampled_check(check_curve, limits), repeat)
    rows.append(
        Row(
            "check_limits, 18 joints x 1,000 segments",
            check_s,
            "sampled check, 100/segment",
            sampled_s,
            "<= 20 ms",
            check_s <= 0.02,
        )
    )
    return rows


def _limit_workload() -> tuple[PiecewisePolynomial, JointLimits]:
    rng = np.random.default_rng(1)
    times = np.cumsum(rng.uniform(0.02, 0.2, 1001))
    curve = interpolate(times, rng.uniform(-1, 1, (1001, JOINTS)), "natural")
    ones = np.ones(JOINTS)
    return curve, JointLimits(-2 * ones, 2 * ones, 40 * ones, 4000 * ones)


def _sampled_check(curve: PiecewisePolynomial, limits: JointLimits) -> bool:
    """What the peers do instead: sample densely and compare (it can miss a peak)."""
    b = curve.breakpoints_s
    t = np.linspace(b[:-1], b[1:], 100, endpoint=False, axis=1).ravel()
    p, v, a = curve.evaluate(t, (0, 1, 2))
    return bool(
        np.all(p >= limits.min_rad)
        and np.all(p <= limits.max_rad)
        and np.all(np.abs(v) <= limits.max_velocity_rad_s)
        and np.all(np.abs(a) <= limits.max_acceleration_rad_s2)
    )


def render(rows: list[Row]) -> str:
    """A plain-text table of the rows."""
    head = ("workload", "ours", "reference", "ratio", "target", "result", "(reference)")
    cells = [
        (
            r.name,
            format_time(r.ours_s),
            format_time(r.reference_s),
            "n/a" if r.ratio is None else f"{r.ratio:.3f}",
            r.target,
            verdict(r.passed),
            f"({r.reference_name})",
        )
        for r in rows
    ]
    return table(head, cells, align="lrrrlll")
