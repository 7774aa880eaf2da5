"""Exact limit check: the true extremes of position, velocity, acceleration and jerk.

On every segment the extreme of ``q^(d)`` is at an end or at a root of ``q^(d+1)``; we take
those roots (closed form up to quadratics, companion-matrix eigenvalues beyond), batched over
segments and joints, and evaluate there. Nothing is sampled, so nothing between samples can
hide. A jump in a derivative at a knot means the next derivative is unbounded there (a velocity
step is an infinite acceleration), and the report says so with ``inf``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from motionkit.continuity import continuity_report
from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import InputError
from motionkit.numbers import float_array

QUANTITIES = ("position", "velocity", "acceleration", "jerk")
# Each quantity's unit, in the code's radians and in the user's degrees (files, the CLI).
UNITS_RAD = {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s^2", "jerk": "rad/s^3"}
UNITS_DEG = {"position": "deg", "velocity": "deg/s", "acceleration": "deg/s^2", "jerk": "deg/s^3"}
# A retiming aims this far inside the limits (relative): rounding cannot then land above one,
# and a retimed motion stays inside the move generator's own margin (1e-7), so it can be a part
# of a sequence.
RETIME_MARGIN = 1e-6
# Rounding allowance when comparing an extreme with its limit.
_LIMIT_SLACK = 1e-12
# The limits a JointLimits holds, inclusive: a little beyond what robot.toml may hold (its
# "Ranges" in docs/formats.md, in degrees), so the exact check's ratios, the retiming's factors
# and the move generator's times stay finite. Positions are bounded in size.
LIMIT_RANGES: dict[str, tuple[float, float]] = {
    "max_velocity_rad_s": (1e-5, 2e4),
    "max_acceleration_rad_s2": (1e-5, 2e6),
    "max_jerk_rad_s3": (1e-5, 2e8),
}
MAX_POSITION_RAD = 2e3


def _as_joint_array(values: ArrayLike, name: str, joints: int | None) -> FloatArray:
    array = np.atleast_1d(float_array(values, name))
    if array.ndim != 1 or (joints is not None and array.size != joints):
        raise InputError(f"{name} must have one value per joint ({joints}), got shape {array.shape}")
    return array


@dataclass(frozen=True, eq=False)
class JointLimits:
    """Per-joint limits, each of shape (joints,). ``max_jerk_rad_s3`` is optional.

    ``names`` (optional) label joints in reports; otherwise they are ``joint 0``, ``joint 1``...
    """

    min_rad: FloatArray
    max_rad: FloatArray
    max_velocity_rad_s: FloatArray
    max_acceleration_rad_s2: FloatArray
    max_jerk_rad_s3: FloatArray | None = None
    names: tuple[str, ...] | None = field(default=None)

    def __post_init__(self) -> None:
        lo = _as_joint_array(self.min_rad, "min_rad", None)
        joints = lo.size
        arrays = {
            "min_rad": lo,
            "max_rad": _as_joint_array(self.max_rad, "max_rad", joints),
            "max_velocity_rad_s": _as_joint_array(self.max_velocity_rad_s, "max_velocity_rad_s", joints),
            "max_acceleration_rad_s2": _as_joint_array(self.max_acceleration_rad_s2, "max_acceleration_rad_s2", joints),
        }
        if self.max_jerk_rad_s3 is not None:
            arrays["max_jerk_rad_s3"] = _as_joint_array(self.max_jerk_rad_s3, "max_jerk_rad_s3", joints)
        names = tuple(self.names) if self.names is not None else tuple(f"joint {j}" for j in range(joints))
        if len(names) != joints:
            raise InputError(f"names has {len(names)} entries for {joints} joints")
        for key, array in arrays.items():
            for j, value in enumerate(array):
                if not math.isfinite(value):
                    raise InputError(f"{key} of {names[j]} is {float(value)!r}; limits must be finite")
                if key in LIMIT_RANGES:
                    low, high = LIMIT_RANGES[key]
                    if not low <= value <= high:
                        raise InputError(f"{key} of {names[j]} is {value:g}; allowed {low:g}..{high:g}")
                elif abs(value) > MAX_POSITION_RAD:
                    raise InputError(
                        f"{key} of {names[j]} is {value:g}; allowed -{MAX_POSITION_RAD:g}..{MAX_POSITION_RAD:g}"
                    )
            array.setflags(write=False)
            object.__setattr__(self, key, array)
        for j in range(joints):
            if not arrays["min_rad"][j] < arrays["max_rad"][j]:
                raise InputError(
                    f"min_rad of {names[j]} ({arrays['min_rad'][j]:g}) is not below max_rad ({arrays['max_rad'][j]:g})"
                )
        object.__setattr__(self, "names", names)

    @property
    def joints(self) -> int:
        """Number of joints."""
        return int(self.min_rad.size)

    def bound(self, derivative: int) -> FloatArray | None:
        """Limit on ``|q^(derivative)|`` for derivatives 1..3 (jerk may be None)."""
        return {1: self.max_velocity_rad_s, 2: self.max_acceleration_rad_s2, 3: self.max_jerk_rad_s3}[derivative]

    def select(self, names: Sequence[str]) -> JointLimits:
        """The limits of the joints ``names``, in that order."""
        mine = self.names or ()
        unknown = next((n for n in names if n not in mine), None)
        if unknown is not None:
            raise InputError(f"limits of joint {unknown!r}, which is not one of {', '.join(mine)}")
        rows = [mine.index(n) for n in names]
        jerk = None if self.max_jerk_rad_s3 is None else self.max_jerk_rad_s3[rows]
        return JointLimits(
            self.min_rad[rows],
            self.max_rad[rows],
            self.max_velocity_rad_s[rows],
            self.max_acceleration_rad_s2[rows],
            jerk,
            tuple(names),
        )

    def acceleration_share(self, share: float) -> JointLimits:
        """These limits with ``share`` of the acceleration and jerk limits, the velocity and
        position limits whole: for a stop (it only slows down) that leaves the rest of the
        acceleration to a motion added to it."""
        jerk = None if self.max_jerk_rad_s3 is None else self.max_jerk_rad_s3 * share
        return JointLimits(
            self.min_rad, self.max_rad, self.max_velocity_rad_s, self.max_acceleration_rad_s2 * share, jerk, self.names
        )

    def merged(self, other: JointLimits) -> JointLimits:
        """These joints' limits, with the rows of the joints that ``other`` names taken from
        ``other`` (each of its names must be one of these; a jerk limit it lacks stays ours)."""
        names = self.names or ()
        unknown = next((n for n in other.names or () if n not in names), None)
        if unknown is not None:
            raise InputError(f"limits of joint {unknown!r}, which is not one of {', '.join(names)}")
        rows = [names.index(n) for n in other.names or ()]
        fields = ["min_rad", "max_rad", "max_velocity_rad_s", "max_acceleration_rad_s2", "max_jerk_rad_s3"]
        arrays: dict[str, FloatArray | None] = {}
        for key in fields:
            mine, theirs = getattr(self, key), getattr(other, key)
            if mine is not None:
                mine = mine.copy()
                if theirs is not None:
                    mine[rows] = theirs
            arrays[key] = mine
        return JointLimits(**arrays, names=names)  # type: ignore[arg-type]


@dataclass(frozen=True)
class Violation:
    """One limit broken: the worst value of a quantity of a joint, and when."""

    joint: str
    quantity: str  # "position", "velocity", "acceleration" or "jerk"
    t_s: float
    value: float  # rad, rad/s, rad/s^2 or rad/s^3; signed for position
    limit: float

    def __str__(self) -> str:
        return (
            f"{self.joint}: {self.quantity} {self.value:.6g} {UNITS_RAD[self.quantity]} at t={self.t_s:.4f} s "
            f"exceeds the limit {self.limit:.6g}"
        )


@dataclass(frozen=True, eq=False)
class LimitReport:
    """Exact extremes per joint, and the limits they break.

    Arrays are (joints,). ``*_t_s`` give the time of each extreme. Quantities a curve leaves
    unbounded (a step in the derivative below) are ``inf`` at the knot where the step is.
    """

    names: tuple[str, ...]
    min_position_rad: FloatArray
    min_position_t_s: FloatArray
    max_position_rad: FloatArray
    max_position_t_s: FloatArray
    max_abs_velocity_rad_s: FloatArray
    max_abs_velocity_t_s: FloatArray
    max_abs_acceleration_rad_s2: FloatArray
    max_abs_acceleration_t_s: FloatArray
    max_abs_jerk_rad_s3: FloatArray
    max_abs_jerk_t_s: FloatArray
    violations: tuple[Violation, ...]
    segment_peaks: FloatArray  # (3, segments, joints): |v|, |a|, |j| peaks per segment

    @property
    def ok(self) -> bool:
        """Whether no limit is broken."""
        return not self.violations

    def stretch(self, limits: JointLimits) -> float:
        """The uniform time stretch that brings the worst peak onto its limit (< 1: room to speed up)."""
        return float(
            stretch_needed(
                self.max_abs_velocity_rad_s, self.max_abs_acceleration_rad_s2, self.max_abs_jerk_rad_s3, limits
            ).max()
        )

    def segment_stretch(self, limits: JointLimits) -> FloatArray:
        """Per segment, the time stretch that would make it just fit, (segments,)."""
        v, a, j = self.segment_peaks
        result: FloatArray = stretch_needed(v, a, j, limits).max(axis=1)
        return result


def stretch_needed(
    velocity: FloatArray, acceleration: FloatArray, jerk: FloatArray | None, limits: JointLimits
) -> FloatArray:
    """The time stretch ``f`` that brings |velocity|, |acceleration| and |jerk| (last axis: the
    joints) onto ``limits``: time scaled by ``f`` divides velocity by ``f``, acceleration by
    ``f**2`` and jerk by ``f**3``, so each ratio enters by its root; ``max`` of the three."""
    need = np.maximum(
        np.abs(velocity) / limits.max_velocity_rad_s, np.sqrt(np.abs(acceleration) / limits.max_acceleration_rad_s2)
    )
    if jerk is not None and limits.max_jerk_rad_s3 is not None:
        need = np.maximum(need, np.cbrt(np.abs(jerk) / limits.max_jerk_rad_s3))
    result: FloatArray = need
    return result


def _roots_in_unit(coeffs: FloatArray) -> FloatArray:
    """Real roots in [0, 1] of polynomials ``sum_k coeffs[k] s**k``; ``coeffs`` (K, ...).

    Returns (..., K-1) with NaN where a root is complex, outside [0, 1] or absent.
    """
    degree = coeffs.shape[0] - 1
    batch = coeffs.shape[1:]
    if degree <= 0:
        return np.full((*batch, 0), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        if degree == 1:
            roots = (-coeffs[0] / coeffs[1])[..., None]
        elif degree == 2:
            c, b, a = coeffs
            disc = b * b - 4 * a * c
            root_disc = np.sqrt(np.where(disc >= 0, disc, np.nan))
            q = -0.5 * (b + np.where(b >= 0, root_disc, -root_disc))
            # q/a and c/q stay accurate when a or c is tiny; -b/2a is the vertex, added so that
            # a double root nudged complex by rounding is still a candidate.
            roots = np.stack([q / a, c / q, -b / (2 * a)], axis=-1)
        else:
            roots = _companion_roots(coeffs)
    return np.where((roots >= 0) & (roots <= 1), roots, np.nan)


def _companion_roots(coeffs: FloatArray) -> FloatArray:
    """Real parts of near-real roots via companion-matrix eigenvalues, batched."""
    degree = coeffs.shape[0] - 1
    flat = coeffs.reshape(degree + 1, -1).T  # (batch, K)
    scale = np.abs(flat).max(axis=1)
    lead = flat[:, -1]
    # A vanishing leading coefficient drops the degree; a tiny stand-in keeps the matrix
    # defined and only adds a root far outside [0, 1].
    tiny = np.abs(lead) <= 1e-13 * scale
    lead = np.where(tiny, np.where(scale > 0, 1e-13 * scale, 1.0), lead)
    companion = np.zeros((flat.shape[0], degree, degree))
    companion[:, 0, :] = -flat[:, -2::-1] / lead[:, None]
    companion[:, np.arange(1, degree), np.arange(degree - 1)] = 1.0
    eig = np.linalg.eigvals(companion)
    real = np.where(np.abs(eig.imag) <= 1e-7 * np.maximum(1.0, np.abs(eig.real)), eig.real, np.nan)
    return real.reshape(*coeffs.shape[1:], degree)


def _candidates(curve: PiecewisePolynomial, derivative: int) -> tuple[FloatArray, FloatArray]:
    """Where ``q^(derivative)`` may be extreme on each segment, and its value there.

    Returns ``(s, value)``, each (segments, joints, candidates), ``s = u / h`` in [0, 1]:
    both ends and every real root of ``q^(derivative+1)`` inside.
    """
    coeffs = curve.derivative(derivative).coeffs  # (K, S, J)
    h = np.diff(curve.breakpoints_s)
    with np.errstate(over="ignore", invalid="ignore"):
        unit: FloatArray = np.where(
            coeffs == 0, 0.0, coeffs * (h[None, :, None] ** np.arange(coeffs.shape[0])[:, None, None])
        )
    if not np.all(np.isfinite(unit)):
        k = int(np.flatnonzero(~np.isfinite(unit).all(axis=(0, 2)))[0])
        raise InputError(f"segment {k} of the curve ({h[k]:g} s long) reaches values beyond what floats hold")
    ends = np.broadcast_to(np.array([0.0, 1.0]), (*unit.shape[1:], 2))
    if unit.shape[0] > 1:
        slope = unit[1:] * np.arange(1, unit.shape[0])[:, None, None]
        roots = np.nan_to_num(_roots_in_unit(slope), nan=0.0)  # an absent root checks s = 0 again
        where = np.concatenate([ends, roots], axis=-1)
    else:
        where = np.array(ends)
    values = np.zeros_like(where)
    for k in range(unit.shape[0] - 1, -1, -1):
        values = values * where + unit[k][..., None]
    return where, values


def _select(where: FloatArray, values: FloatArray, better: Callable[..., Any]) -> tuple[FloatArray, FloatArray]:
    """The best candidate per segment and joint: a loop over the few candidates, not argmax."""
    best, at = values[..., 0].copy(), where[..., 0].copy()
    for c in range(1, values.shape[-1]):
        wins = better(values[..., c], best)
        best = np.where(wins, values[..., c], best)
        at = np.where(wins, where[..., c], at)
    return best, at


def segment_peaks(curve: PiecewisePolynomial, derivative: int) -> tuple[FloatArray, FloatArray]:
    """Exact max of ``|q^(derivative)|`` on every segment and its time, each (segments, joints)."""
    where, values = _candidates(curve, derivative)
    peak, at = _select(where, np.abs(values), np.greater)
    return peak, curve.breakpoints_s[:-1, None] + np.diff(curve.breakpoints_s)[:, None] * at


def _overall(values: FloatArray, times: FloatArray, better: Callable[..., Any]) -> tuple[FloatArray, FloatArray]:
    """Best over segments per joint: (joints,) values and times."""
    seg = np.argmax(values, axis=0) if better is np.greater else np.argmin(values, axis=0)
    cols = np.arange(values.shape[1])
    return values[seg, cols], times[seg, cols]


def segment_range(curve: PiecewisePolynomial) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Exact lowest and highest position on every segment, and when: ``(low_rad, low_t_s,
    high_rad, high_t_s)``, each (segments, joints)."""
    where, values = _candidates(curve, 0)
    starts, h = curve.breakpoints_s[:-1, None], np.diff(curve.breakpoints_s)[:, None]
    low, low_at = _select(where, values, np.less)
    high, high_at = _select(where, values, np.greater)
    return low, starts + h * low_at, high, starts + h * high_at


def position_range(curve: PiecewisePolynomial) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Exact lowest and highest position per joint, and when: ``(min_rad, min_t_s, max_rad,
    max_t_s)``, each (joints,). The position half of :func:`check_limits`, for callers (the move
    generator) that need only it."""
    low, low_t, high, high_t = segment_range(curve)
    min_pos, min_t = _overall(low, low_t, np.less)
    max_pos, max_t = _overall(high, high_t, np.greater)
    return min_pos, min_t, max_pos, max_t


def expect_limits(limits: object) -> None:
    """TypeError unless ``limits`` is a :class:`JointLimits` (a wrong type is a programming
    mistake, as in Python's own functions; a wrong value is an InputError)."""
    if not isinstance(limits, JointLimits):
        raise TypeError(f"limits must be a JointLimits, got {type(limits).__name__}")


def check_limits(curve: PiecewisePolynomial, limits: JointLimits) -> LimitReport:
    """Exact extremes of ``curve`` against ``limits``; see :class:`LimitReport`."""
    expect_limits(limits)
    if limits.joints != curve.joints:
        raise InputError(f"limits are for {limits.joints} joints, the curve has {curve.joints}")
    names = limits.names or ()
    min_pos, min_t, max_pos, max_t = position_range(curve)

    continuity = continuity_report(curve)
    peaks, peak_times, segment_peaks_ = [], [], []
    for d in (1, 2, 3):
        segment_peak, segment_t = segment_peaks(curve, d)
        value, when = _overall(segment_peak, segment_t, np.greater)
        # a step in q^(d-1) at a knot is an unbounded q^(d) there, on both segments it joins
        steps = continuity.steps[:, d - 1, :]  # (knots, joints)
        if steps.any():
            for k, j in zip(*np.nonzero(steps), strict=True):
                if np.isfinite(value[j]):
                    value[j], when[j] = np.inf, continuity.knots_s[k]
                segment_peak[[k, (k + 1) % curve.segments], j] = np.inf
        peaks.append(value)
        peak_times.append(when)
        segment_peaks_.append(segment_peak)

    violations: list[Violation] = []
    for j in range(curve.joints):
        lo_lim, hi_lim = float(limits.min_rad[j]), float(limits.max_rad[j])
        if min_pos[j] < lo_lim - _LIMIT_SLACK * max(1.0, abs(lo_lim)):
            violations.append(Violation(names[j], "position", float(min_t[j]), float(min_pos[j]), lo_lim))
        if max_pos[j] > hi_lim + _LIMIT_SLACK * max(1.0, abs(hi_lim)):
            violations.append(Violation(names[j], "position", float(max_t[j]), float(max_pos[j]), hi_lim))
        for d in (1, 2, 3):
            bound = limits.bound(d)
            if bound is None:
                continue
            if peaks[d - 1][j] > bound[j] * (1 + _LIMIT_SLACK):
                violations.append(
                    Violation(
                        names[j],
                        QUANTITIES[d],
                        float(peak_times[d - 1][j]),
                        float(peaks[d - 1][j]),
                        float(bound[j]),
                    )
                )
    return LimitReport(
        names=names,
        min_position_rad=min_pos,
        min_position_t_s=min_t,
        max_position_rad=max_pos,
        max_position_t_s=max_t,
        max_abs_velocity_rad_s=peaks[0],
        max_abs_velocity_t_s=peak_times[0],
        max_abs_acceleration_rad_s2=peaks[1],
        max_abs_acceleration_t_s=peak_times[1],
        max_abs_jerk_rad_s3=peaks[2],
        max_abs_jerk_t_s=peak_times[2],
        violations=tuple(violations),
        segment_peaks=np.stack(segment_peaks_),
    )
