"""Retiming: fit keyframe times to the joint limits (a new curve, with the same interface as
the one it came from). Re-parameterising by arc length is :mod:`motionkit.arclength`."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import KeyframeError, LimitError
from motionkit.families import INTERPOLATING, fit
from motionkit.families.keyframes import Keyframes, make_keyframes
from motionkit.limits import RETIME_MARGIN, JointLimits, LimitReport, check_limits, expect_limits
from motionkit.topp import compose, path_time, retime_path

_MAX_ITERATIONS = 60
# Options in units per second: a curve refitted at new times could not keep them as given
# (retimed along its path, a zero stays zero and the rest scale with the path's speed).
_TIMED_OPTIONS = frozenset({"velocities_rad_s", "accelerations_rad_s2", "end_velocities_rad_s"})
# The methods whose path passes through every keyframe with finite accelerations: the ones
# retimed along their path too (linear's velocity steps have no such timing).
PATH_METHODS = INTERPOLATING - {"linear"}


@dataclass(frozen=True, eq=False)
class Retiming:
    """Result of :func:`fit_to_limits`.

    ``times_s`` (when each keyframe pose is reached) has the shape of the keyframe times given;
    ``period_s`` is the new period of a loop given with one (else None). ``timing`` is set when
    the result is the keyframes' own path on a new timing (see :mod:`motionkit.topp`), not the
    method refitted at ``times_s``. Unpacks as ``new_times_s, curve = fit_to_limits(...)``.
    """

    times_s: FloatArray
    period_s: float | None
    curve: PiecewisePolynomial
    report: LimitReport
    duration_s: float
    uniform_duration_s: float
    lower_bound_s: float
    iterations: int
    # When the keyframes' path is traversed on a new timing rather than refitted at new times:
    # s(t) as motionkit.topp.path_time(*timing, periodic) builds it (times, path times), which a
    # motion file holds as its [timing] table. None: the curve is the method refitted at times_s.
    timing: tuple[FloatArray, FloatArray] | None = None

    def __iter__(self) -> Iterator[Any]:
        # the documented two-value unpacking; the other fields are read by name
        return iter((self.times_s, self.curve))


_OVERSHOOT = "time cannot cure a position overshoot: use method 'monotone' (never overshoots) or move the keyframe"


def _incurable(report: LimitReport, source: str, overshoot: str = _OVERSHOOT) -> None:
    """Raise for violations that no timing can cure; ``source`` says what made the curve (e.g.
    "with method 'linear'"), ``overshoot`` what to do of a position beyond a limit."""
    for v in report.violations:
        if v.quantity == "position":
            raise LimitError(
                f"{v.joint} reaches {v.value:.4g} rad at t={v.t_s:.3f} s, beyond its limit {v.limit:.4g} rad; "
                f"{overshoot}",
                v,
                overshoot,
            )
        if math.isinf(v.value):
            below = {"velocity": "position", "acceleration": "velocity", "jerk": "acceleration"}[v.quantity]
            need = {"velocity": "C0", "acceleration": "C1 (e.g. catmull-rom)", "jerk": "C2 (e.g. natural)"}
            remedy = f"the {v.quantity} is unbounded whatever the timing; use a {need[v.quantity]} method"
            raise LimitError(f"{v.joint}: {source} the {below} steps at t={v.t_s:.3f} s, so {remedy}", v, remedy)


def _segment_bounds(keys: Keyframes, limits: JointLimits) -> FloatArray:
    """Per segment, the time the slowest joint needs to cross it at full speed, (segments,)."""
    steps = np.abs(np.diff(keys.poses_rad, axis=0)) / limits.max_velocity_rad_s
    result: FloatArray = steps.max(axis=1)
    return result


@dataclass(frozen=True, eq=False)
class _Fitted:
    keys: Keyframes
    curve: PiecewisePolynomial
    report: LimitReport

    @property
    def duration_s(self) -> float:
        return float(self.keys.times_s[-1] - self.keys.times_s[0])


@dataclass(frozen=True, eq=False)
class _Refitter:
    """Fits one method's keyframes at new segment lengths and checks them exactly."""

    keys: Keyframes
    method: str
    options: dict[str, Any]
    limits: JointLimits

    def at(self, h: FloatArray) -> _Fitted:
        times = self.keys.times_s[0] + np.concatenate([[0.0], np.cumsum(h)])
        keys = Keyframes(times, self.keys.poses_rad, self.keys.periodic)
        curve = fit(keys, self.method, **self.options)
        return _Fitted(keys, curve, check_limits(curve, self.limits))

    def feasible(self, h: FloatArray) -> _Fitted | None:
        fitted = self.at(h)
        if not fitted.report.ok:  # rounding in the refit of a global spline: one more nudge
            fitted = self.at(h * (1 + 1e-6))
        return fitted if fitted.report.ok else None


def _search(refit: _Refitter, ratios: FloatArray, uniform_h: FloatArray) -> tuple[FloatArray, int]:
    """Per-segment lengths that beat uniform scaling, if found; and the iterations used.

    Any timing scaled by its own worst ratio just fits (families are equivariant under uniform
    time scaling), so every iterate yields a feasible candidate of known length.
    """
    pause = ratios <= 0
    floor = _segment_bounds(refit.keys, refit.limits)
    best_h, best_total = uniform_h, float(uniform_h.sum())
    h = np.where(pause, uniform_h, refit.keys.durations_s * ratios)
    iterations = 0
    for iterations in range(1, _MAX_ITERATIONS + 1):  # noqa: B007 - returned
        report = refit.at(h).report
        need = report.segment_stretch(refit.limits)
        total = float(h.sum()) * float(need.max()) * (1 + RETIME_MARGIN)
        # a global spline's path moves when its keyframes move apart unevenly: an iterate that
        # overshoots a position limit is no candidate (uniform scaling would not cure it)
        overshoots = any(v.quantity == "position" for v in report.violations)
        if not overshoots and total < best_total:
            best_h, best_total = h * (total / float(h.sum())), total
        if np.all(np.abs(need[~pause] - 1) < 1e-6):
            break
        # a damped fixed-point step towards need == 1 on every segment that moves, kept between
        # the segment's own bound (its mean speed cannot beat the limit) and its uniformly
        # scaled length (stretching an end segment of a global spline can feed on itself)
        h = np.clip(h * np.where(pause, 1.0, np.clip(need, 0.5, 2.0)), floor, uniform_h)
    return best_h, iterations


def fit_to_limits(
    times_s: ArrayLike,
    poses_rad: ArrayLike,
    limits: JointLimits,
    method: str = "natural",
    periodic: bool = False,
    period_s: float | None = None,
    **options: Any,
) -> Retiming:
    """The shortest timing found for which the exact limit check passes.

    First the exact uniform factor ``f = max(v ratio, sqrt(a ratio), cbrt(j ratio))`` (which may
    speed a slow motion up); then every segment is stretched or shrunk by its own factor and the
    curve refitted, until every segment just fits. The shortest feasible timing seen wins, and
    never loses to uniform scaling. Segments in which no joint moves keep their uniformly scaled
    length (they are pauses). ``lower_bound_s`` (each segment crossed at the slowest joint's
    full speed) holds for interpolating methods.

    Where a retiming along the keyframes' own path is shorter (:mod:`motionkit.topp`: the
    time-optimal timing of the path, as a C2 timing ``s(t)``), that is the result, with
    ``timing`` set; it also retimes methods with per-second options (given velocities and
    accelerations), which a refit at new times could not keep: zeros stay zero, the rest scale
    with the path's speed. A motion in which no joint moves is returned as it is.

    Raises
    ------
    LimitError
        When time cannot help: a position overshoot (use ``monotone``), or a method whose
        velocity or acceleration steps at knots make a limit unbounded.
    """
    expect_limits(limits)
    keys = make_keyframes(times_s, poses_rad, periodic, period_s)
    if limits.joints != keys.joints:
        raise KeyframeError(f"limits are for {limits.joints} joints, the keyframes have {keys.joints}")
    refit = _Refitter(keys, method, dict(options), limits)
    original = refit.at(keys.durations_s)
    _incurable(original.report, f"with method {method!r}")
    ratios = original.report.segment_stretch(limits)
    given = np.asarray(times_s, dtype=np.float64)
    if float(ratios.max()) <= 0:  # no joint moves: a pose held, within every limit at any pace
        duration = original.duration_s
        held_period = duration if (periodic and period_s is not None) else None
        bound = float(_segment_bounds(keys, limits).sum())
        return Retiming(given.copy(), held_period, original.curve, original.report, duration, duration, bound, 0)
    uniform_s = original.duration_s * float(ratios.max()) * (1 + RETIME_MARGIN)
    lower_s = float(_segment_bounds(keys, limits).sum())
    candidates: list[Retiming] = []
    if not set(options) & _TIMED_OPTIONS:  # refitting at new times keeps per-second options only if there are none
        uniform_h = keys.durations_s * float(ratios.max()) * (1 + RETIME_MARGIN)
        scaled = refit.feasible(uniform_h)
        if scaled is None:
            raise LimitError(
                "scaling the timing onto the limits did not pass the exact check; please report this motion"
            )
        uniform_s = scaled.duration_s
        best_h, iterations = _search(refit, ratios, uniform_h)
        searched = refit.feasible(best_h) if best_h is not uniform_h else None
        best = searched if searched is not None and searched.duration_s <= scaled.duration_s else scaled
        candidates.append(
            Retiming(
                best.keys.times_s[: given.size],
                best.duration_s if (periodic and period_s is not None) else None,
                best.curve,
                best.report,
                best.duration_s,
                uniform_s,
                lower_s,
                iterations,
            )
        )
    path = None
    if method in PATH_METHODS:
        try:
            path = retime_path(original.curve, limits)
        except LimitError:  # s(t) strays outside a piece of the path and leaves a limit: none
            if not candidates:
                raise
    if path is not None:
        candidates.append(
            Retiming(
                path.breakpoint_times_s[: given.size],
                path.curve.duration_s if (periodic and period_s is not None) else None,
                path.curve,
                path.report,
                path.curve.duration_s,
                uniform_s,
                lower_s,
                path.rounds,
                (path.table_t_s, path.table_path_s),
            )
        )
    if not candidates:
        raise KeyframeError(
            f"method {method!r} with option {sorted(set(options) & _TIMED_OPTIONS)[0]!r} (per second) can only be "
            "retimed along its path, which this method does not keep; scale it with curve.time_scaled(factor)"
        )
    return min(candidates, key=lambda r: r.duration_s)


def retime_along(
    curve: PiecewisePolynomial,
    limits: JointLimits,
    times_s: ArrayLike | None = None,
    poses_rad: ArrayLike | None = None,
    period_s: float | None = None,
    source: str = "with its eases",
    overshoot: str = _OVERSHOOT,
) -> Retiming:
    """``curve`` (made otherwise than by one method refitted: a file's eased keys, a layered
    file's composition) retimed along its own path, with ``timing`` set: the time-optimal timing
    of the path (:mod:`motionkit.topp`), or the curve scaled uniformly onto its limits where that
    is shorter (the path's timing models no jerk limit, and its grid costs a little). With the
    keyframes it passes through, ``times_s`` of the result is when each is reached and
    ``lower_bound_s`` their bound; without, ``times_s`` is empty and the bound NaN. Raises
    LimitError where no timing cures the curve (``source`` and ``overshoot`` word it)."""
    expect_limits(limits)
    periodic = curve.periodic
    report = check_limits(curve, limits)
    _incurable(report, source, overshoot)
    factor = float(report.segment_stretch(limits).max()) * (1 + RETIME_MARGIN)
    path = retime_path(curve, limits)
    table_t, table_path, timed, timed_report = path.table_t_s, path.table_path_s, path.curve, path.report
    if curve.duration_s * factor < timed.duration_s:
        uniform_path = curve.breakpoints_s
        uniform_t = curve.start_s + (uniform_path - curve.start_s) * factor
        scaled = compose(curve, path_time(uniform_t, uniform_path, periodic), periodic)
        scaled_report = check_limits(scaled, limits)
        if scaled_report.ok:
            table_t, table_path, timed, timed_report = uniform_t, uniform_path, scaled, scaled_report
    reached, lower = np.zeros(0), math.nan
    if times_s is not None and poses_rad is not None:
        keys = make_keyframes(times_s, poses_rad, periodic, period_s)
        if limits.joints != keys.joints:
            raise KeyframeError(f"limits are for {limits.joints} joints, the keyframes have {keys.joints}")
        reached = table_t[np.searchsorted(table_path, np.asarray(times_s, dtype=np.float64))]
        lower = float(_segment_bounds(keys, limits).sum())
    return Retiming(
        reached,
        timed.duration_s if (periodic and period_s is not None) else None,
        timed,
        timed_report,
        timed.duration_s,
        curve.duration_s * factor,
        lower,
        path.rounds,
        (table_t, table_path),
    )


_POWER = {"velocity": 1, "acceleration": 2, "jerk": 3}


@dataclass(frozen=True)
class Active:
    """The limit a retimed motion runs closest to between two keyframes: its quantity
    (velocity, acceleration, jerk), the joint, and the fraction of the limit reached."""

    segment: int
    quantity: str
    joint: str
    fraction: float


def active_limits(result: Retiming, limits: JointLimits) -> list[Active]:
    """Per segment between keyframes, the limit that bounds ``result``'s pace there."""
    curve, report = result.curve, result.report
    v, a, j = report.segment_peaks
    ratios = {"velocity": v / limits.max_velocity_rad_s, "acceleration": a / limits.max_acceleration_rad_s2}
    if limits.max_jerk_rad_s3 is not None:
        ratios["jerk"] = j / limits.max_jerk_rad_s3
    reached = np.asarray(result.times_s, dtype=np.float64)
    if curve.periodic:
        reached = np.r_[reached, curve.end_s]
    starts = curve.breakpoints_s[:-1]
    segment = np.clip(np.searchsorted(reached, starts, side="right") - 1, 0, reached.size - 2)
    names = limits.names or tuple(f"joint {k}" for k in range(limits.joints))
    found: list[Active] = []
    for k in range(reached.size - 1):
        pieces = segment == k
        if not pieces.any():
            continue
        # the one that would need the most stretch: v by its ratio, a by its root, j by its cube root
        best = max(ratios, key=lambda q: float(ratios[q][pieces].max()) ** (1 / _POWER[q]))
        joint = int(np.argmax(ratios[best][pieces].max(axis=0)))
        found.append(Active(k, best, names[joint], float(ratios[best][pieces].max())))
    return found
