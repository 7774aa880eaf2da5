"""Retiming: fit keyframe times to the joint limits, and re-parameterise by arc length.

Both return new curves with the same interface as the one they came from.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import KeyframeError, LimitError
from motionkit.families import fit
from motionkit.families.keyframes import Keyframes, make_keyframes
from motionkit.families.quintic import quintic_segments
from motionkit.limits import JointLimits, LimitReport, check_limits

# Scaling exactly onto a limit can land one rounding step above it; aim this far inside.
_MARGIN = 1e-9
_MAX_ITERATIONS = 60
# Options in units per second: a retimed curve could not keep them as given.
_TIMED_OPTIONS = frozenset({"velocities_rad_s", "accelerations_rad_s2", "end_velocities_rad_s"})


@dataclass(frozen=True, eq=False)
class Retiming:
    """Result of :func:`fit_to_limits`.

    ``times_s`` has the shape of the keyframe times given; ``period_s`` is the new period of a
    loop given with one (else None). Unpacks as ``new_times_s, curve = fit_to_limits(...)``.
    """

    times_s: FloatArray
    period_s: float | None
    curve: PiecewisePolynomial
    report: LimitReport
    duration_s: float
    uniform_duration_s: float
    lower_bound_s: float
    iterations: int

    def __iter__(self) -> Iterator[Any]:
        # the documented two-value unpacking; the other fields are read by name
        return iter((self.times_s, self.curve))


def _ratios(report: LimitReport, limits: JointLimits) -> FloatArray:
    """Per segment: the time-stretch factor that would make it just fit, (segments,).

    Velocity scales with 1/f, acceleration 1/f^2, jerk 1/f^3, so each ratio enters by its root.
    """
    v, a, j = report.segment_peaks  # (segments, joints) each
    need = np.maximum(v / limits.max_velocity_rad_s, np.sqrt(a / limits.max_acceleration_rad_s2))
    if limits.max_jerk_rad_s3 is not None:
        need = np.maximum(need, np.cbrt(j / limits.max_jerk_rad_s3))
    result: FloatArray = need.max(axis=1)
    return result


def _incurable(report: LimitReport, method: str) -> None:
    """Raise for violations that no timing can cure."""
    for v in report.violations:
        if v.quantity == "position":
            raise LimitError(
                f"{v.joint} reaches {v.value:.4g} rad at t={v.t_s:.3f} s, beyond its limit "
                f"{v.limit:.4g} rad; time cannot cure a position overshoot: use method 'monotone' "
                "(never overshoots) or move the keyframe"
            )
        if math.isinf(v.value):
            below = {"velocity": "position", "acceleration": "velocity", "jerk": "acceleration"}[v.quantity]
            need = {"velocity": "C0", "acceleration": "C1 (e.g. catmull-rom)", "jerk": "C2 (e.g. natural)"}
            raise LimitError(
                f"{v.joint}: with method {method!r} the {below} steps at t={v.t_s:.3f} s, so the "
                f"{v.quantity} is unbounded whatever the timing; use a {need[v.quantity]} method"
            )


def _segment_bounds(keys: Keyframes, limits: JointLimits) -> FloatArray:
    """Per segment, the time the slowest joint needs to cross it at full speed, (segments,)."""
    steps = np.abs(np.diff(keys.poses_rad, axis=0)) / limits.max_velocity_rad_s
    result: FloatArray = steps.max(axis=1)
    return result


def fit_to_limits(
    times_s: ArrayLike,
    poses_rad: ArrayLike,
    limits: JointLimits,
    method: str = "natural",
    periodic: bool = False,
    period_s: float | None = None,
    **options: Any,
) -> Retiming:
    """The shortest keyframe timing found for which the exact limit check passes.

    First the exact uniform factor ``f = max(v ratio, sqrt(a ratio), cbrt(j ratio))`` (which may
    speed a slow motion up); then every segment is stretched or shrunk by its own factor and the
    curve refitted, until every segment just fits. The shortest feasible timing seen wins, and
    never loses to uniform scaling. Segments in which no joint moves keep their uniformly scaled
    length (they are pauses). ``lower_bound_s`` (each segment crossed at the slowest joint's
    full speed) holds for interpolating methods.

    Raises
    ------
    LimitError
        When time cannot help: a position overshoot (use ``monotone``), or a method whose
        velocity or acceleration steps at knots make a limit unbounded.
    """
    keys = make_keyframes(times_s, poses_rad, periodic, period_s)
    if limits.joints != keys.joints:
        raise KeyframeError(f"limits are for {limits.joints} joints, the keyframes have {keys.joints}")
    timed = sorted(set(options) & _TIMED_OPTIONS)
    if timed:
        raise KeyframeError(
            f"fit_to_limits moves keyframes in time, and option {timed[0]!r} (per second) would not "
            "move with them; retime a curve with explicit velocities by curve.time_scaled(factor)"
        )
    curve = fit(keys, method, **options)
    report = check_limits(curve, limits)
    _incurable(report, method)
    h0 = keys.durations_s
    ratios = _ratios(report, limits)
    uniform = float(ratios.max()) * (1 + _MARGIN)
    if uniform <= 0:
        raise LimitError("no joint moves: there is nothing to time")

    def attempt(h: FloatArray) -> tuple[Keyframes, PiecewisePolynomial, LimitReport]:
        times = keys.times_s[0] + np.concatenate([[0.0], np.cumsum(h)])
        trial = Keyframes(times, keys.poses_rad, keys.periodic)
        fitted = fit(trial, method, **options)
        return trial, fitted, check_limits(fitted, limits)

    def feasible(h: FloatArray) -> tuple[Keyframes, PiecewisePolynomial, LimitReport] | None:
        result = attempt(h)
        if not result[2].ok:  # rounding in the refit of a global spline: one more nudge
            result = attempt(h * (1 + 1e-6))
        return result if result[2].ok else None

    uniform_h = h0 * uniform
    # Any timing scaled by its own worst ratio just fits (families are equivariant under
    # uniform time scaling), so every iterate yields a feasible candidate of known length.
    best_h, best_total = uniform_h, float(uniform_h.sum())
    pause = ratios <= 0
    floor = _segment_bounds(keys, limits)
    h = h0 * np.where(pause, uniform, ratios)
    iterations = 0
    for iterations in range(1, _MAX_ITERATIONS + 1):  # noqa: B007 - reported below
        trial = attempt(h)[2]
        need = _ratios(trial, limits)
        worst = float(need.max()) * (1 + _MARGIN)
        # a global spline's path moves when its keyframes move apart unevenly: an iterate that
        # overshoots a position limit is no candidate (uniform scaling would not cure it)
        overshoots = any(v.quantity == "position" for v in trial.violations)
        if not overshoots and float(h.sum()) * worst < best_total:
            best_h, best_total = h * worst, float(h.sum()) * worst
        if np.all(np.abs(need[~pause] - 1) < 1e-6):
            break
        # damped fixed-point step towards need == 1 on every segment that moves
        # within [the segment's own bound (its mean speed cannot beat the limit), its length
        # under uniform scaling]: stretching an end segment of a global spline can feed on itself
        h = np.clip(h * np.where(pause, 1.0, np.clip(need, 0.5, 2.0)), floor, uniform_h)
    scaled = feasible(uniform_h)
    if scaled is None:
        raise LimitError(
            "scaling the timing onto the limits did not pass the exact check; please report this motion"
        )
    best = (feasible(best_h) if best_h is not uniform_h else None) or scaled

    def length(result: tuple[Keyframes, PiecewisePolynomial, LimitReport]) -> float:
        return float(result[0].times_s[-1] - result[0].times_s[0])

    uniform_duration = length(scaled)
    if length(best) > uniform_duration:
        best = scaled
    final_keys, final_curve, final_report = best
    duration = length(best)
    given = np.asarray(times_s, dtype=np.float64)
    new_times = final_keys.times_s[: given.size]
    new_period = duration if (periodic and period_s is not None) else None
    return Retiming(
        times_s=new_times,
        period_s=new_period,
        curve=final_curve,
        report=final_report,
        duration_s=duration,
        uniform_duration_s=uniform_duration,
        lower_bound_s=float(_segment_bounds(keys, limits).sum()),
        iterations=iterations,
    )


# --------------------------------------------------------------------------------- arc length
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)


# Knots are added until the path turns by at most this much between neighbours.
_MAX_TURN_PER_PIECE_RAD = math.radians(2.0)
_PROBES_PER_SEGMENT = 64


def _arc_grid(curve: PiecewisePolynomial, knots_per_segment: int) -> FloatArray:
    """Knot times: at least ``knots_per_segment`` per segment, more where the path turns."""
    b = curve.breakpoints_s
    probe = np.linspace(0.0, 1.0, _PROBES_PER_SEGMENT + 1)
    t = b[:-1, None] + np.diff(b)[:, None] * probe  # (segments, probes + 1)
    v = curve(t.ravel(), 1).reshape(*t.shape, -1)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    unit = np.divide(v, norm, out=np.zeros_like(v), where=norm > 0)
    cosine = np.clip(np.einsum("spj,spj->sp", unit[:, :-1], unit[:, 1:]), -1.0, 1.0)
    turn = np.arccos(cosine).sum(axis=1)
    pieces = np.maximum(knots_per_segment, np.ceil(turn / _MAX_TURN_PER_PIECE_RAD)).astype(int)
    pieces = np.minimum(pieces, 4096)
    inner = [b[i] + (b[i + 1] - b[i]) * np.arange(n) / n for i, n in enumerate(pieces.tolist())]
    return np.concatenate([*inner, b[-1:]])


def reparameterise_by_arc_length(
    curve: PiecewisePolynomial, speed_rad_s: float, knots_per_segment: int = 16
) -> PiecewisePolynomial:
    """The same joint-space path traversed at constant speed ``speed_rad_s`` (Euclidean norm
    of the joint velocity vector): the lecture's curve "parameterised by arcs".

    Each segment is cut into at least ``knots_per_segment`` pieces, and into more where the
    path turns (at most 2 degrees per piece); arc length comes from 8-point
    Gauss-Legendre quadrature on each piece; the new curve is a quintic Hermite through the
    same points at times ``arc length / speed``, with the unit tangent times speed as velocity
    and the curvature vector times speed squared as acceleration. It is C2 and its speed stays
    within a small fraction of ``speed_rad_s`` (the tests measure it). A path that stops and
    turns back on itself has no constant-speed form: that is refused.
    """
    speed = float(speed_rad_s)
    if not (math.isfinite(speed) and speed > 0):
        raise KeyframeError(f"speed_rad_s must be finite and > 0, got {speed_rad_s!r}")
    if knots_per_segment < 1:
        raise KeyframeError(f"knots_per_segment must be >= 1, got {knots_per_segment}")
    b = curve.breakpoints_s
    grid = _arc_grid(curve, knots_per_segment)
    piece = np.diff(grid)
    mids = (grid[:-1, None] + piece[:, None] * (_GAUSS_NODES + 1) / 2).ravel()
    rates = np.linalg.norm(curve(mids, 1), axis=1).reshape(piece.size, -1)
    arc = np.concatenate([[0.0], np.cumsum(rates @ _GAUSS_WEIGHTS * piece / 2)])
    p, v, a = curve.evaluate(grid, (0, 1, 2))
    moving = np.diff(arc) > 1e-12 * max(arc[-1], 1e-300)
    if not moving.any():
        raise KeyframeError("the path has zero length: nothing to traverse")
    norm = np.linalg.norm(v, axis=1)
    tangent = np.zeros_like(v)
    curvature = np.zeros_like(v)
    fast = norm > 1e-9 * max(float(norm.max()), 1e-300)
    tangent[fast] = v[fast] / norm[fast, None]
    along = np.einsum("nj,nj->n", a, tangent)
    curvature[fast] = (a[fast] - along[fast, None] * tangent[fast]) / norm[fast, None] ** 2
    chords = np.diff(p, axis=0)
    for i in np.flatnonzero(~fast):
        # at a standstill the path's direction is that of the chord leaving it (or arriving)
        ahead = chords[i] if i < chords.shape[0] else chords[0] if curve.periodic else chords[i - 1]
        tangent[i] = ahead / max(float(np.linalg.norm(ahead)), 1e-300)
    turns = np.einsum("nj,nj->n", tangent[:-1], tangent[1:]) < 0
    if turns.any():
        at = float(grid[int(np.flatnonzero(turns)[0]) + 1])
        raise KeyframeError(
            f"the path stops and turns back near t={at:.4g} s: constant joint-space speed would need "
            "an infinite acceleration there; split the motion at that point"
        )
    keep = np.concatenate([[True], moving])  # drop knots that add no length
    new_times = arc[keep] / speed
    keys = Keyframes(new_times + b[0], p[keep], curve.periodic)
    return quintic_segments(keys, tangent[keep] * speed, curvature[keep] * speed**2)
