"""Time-optimal retiming of a path: how fast a curve's path can be traversed within the limits.

A curve ``q(s)`` (its own time ``s`` is the path's parameter) is traversed as ``q(s(t))``. With
``x = (ds/dt)**2`` the joint velocity is ``q'(s) sqrt(x)`` and the joint acceleration
``q''(s) x + q'(s) s''``: the velocity limits bound ``x``, and the acceleration limits bound
``s''`` by lines in ``x``. On a grid in ``s``, with ``s''`` constant between grid points, a
backward pass finds at every point the highest ``x`` from which the end can still be reached,
and a forward pass then takes the highest ``x`` it may: the time-optimal timing of the grid
(Bobrow, Dubowsky and Gibson 1985; the reachability form and its "interpolation"
discretisation, each step's ``s''`` held at both of its ends, are Pham and Pham 2018, "A new
approach to time-optimal path parameterization based on reachability analysis").

The timing becomes a motion again through ``s(t)``: a C2 cubic spline through the grid points
at the timing's times (clamped to its end speeds, or periodic for a loop), composed exactly
with the path (a cubic path gives degree 9 pieces, a quintic one degree 15), so every grid
point, every keyframe among them, is reached in order. The exact check judges the result.
Where a piece breaks a limit (the spline rounds the timing's corners), the limits at its grid
points are tightened by the breach and the timing found again; what is left after a few
rounds is taken by one uniform stretch, so the result always passes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import LimitError
from motionkit.families import interpolate
from motionkit.limits import RETIME_MARGIN, JointLimits, LimitReport, check_limits, stretch_needed

_TIGHTEN_ROUNDS = 8
_SAMPLES = np.linspace(0.0, 1.0, 9)  # where the rounds look inside each segment
_SAMPLING_ALLOWANCE = 1e-3  # peaks between those samples: stretched for once, rather than checked twice
_GRID_POINTS = 400
_STILL = 1e-12  # |dq/ds| below this: the joint does not move along the path there


@dataclass(frozen=True, eq=False)
class GridTiming:
    """A path's timing on its grid: path times ``s`` (the curve's own), ``x = (ds/dt)**2`` and
    the times ``t`` at which each grid point is reached."""

    s: FloatArray
    x: FloatArray
    t: FloatArray


def grid_of(curve: PiecewisePolynomial, per_segment: int) -> FloatArray:
    """Path times: every breakpoint of ``curve`` and ``per_segment - 1`` evenly between each pair."""
    b = curve.breakpoints_s
    inner = b[:-1, None] + np.diff(b)[:, None] * np.arange(per_segment)[None, :] / per_segment
    return np.concatenate([inner.ravel(), b[-1:]])


@dataclass(frozen=True, eq=False)
class _Rows:
    """Each step's acceleration limits as ``alpha + beta x <= s'' <= -alpha + beta x`` (one row
    per joint at each end of the step; ``alpha = -inf`` where a row binds nothing), and the
    highest ``x`` each grid point allows."""

    alpha: FloatArray  # (steps, rows)
    beta: FloatArray
    cap: FloatArray  # (points,)


def _rows(curve: PiecewisePolynomial, limits: JointLimits, s: FloatArray, slow: FloatArray, rest_x: float) -> _Rows:
    _, first, second = curve.evaluate(s, (0, 1, 2))
    v = limits.max_velocity_rad_s[None, :] / slow[:, None]
    a = limits.max_acceleration_rad_s2[None, :] / slow[:, None] ** 2
    step = np.diff(s)[:, None]
    # at the step's start: q' s'' + q'' x; at its end, where x has grown by 2 step s'':
    # (q' + 2 step q'') s'' + q'' x, the end's q' and q''
    p = np.concatenate([first[:-1], first[1:] + 2 * step * second[1:]], axis=1)
    r = np.concatenate([second[:-1], second[1:]], axis=1)
    bound = np.concatenate([a[:-1], a[1:]], axis=1)
    moving = np.abs(p) > _STILL
    # a joint that barely moves caps nothing: its quotient overflows to inf, as it should
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        alpha = np.where(moving, -bound / np.abs(p), -np.inf)
        beta = np.where(moving, -r / p, 0.0)
        speed_cap = np.where(np.abs(first) > _STILL, (v / np.abs(first)) ** 2, np.inf).min(axis=1)
        still_cap = np.where(~moving & (np.abs(r) > 0), bound / np.abs(r), np.inf).min(axis=1)
        # every row's lower bound below every row's upper bound: (beta_j - beta_k) x <= -alpha_j - alpha_k
        gap = beta[:, :, None] - beta[:, None, :]
        room = -alpha[:, :, None] - alpha[:, None, :]
        pair_cap = np.where((gap > 0) & np.isfinite(room), room / gap, np.inf).min(axis=(1, 2))
    step_cap = np.minimum(still_cap, pair_cap)
    cap = speed_cap.copy()
    cap[:-1] = np.minimum(cap[:-1], step_cap)
    # where no joint moves at all (a pause) nothing bounds the speed along the path: it is
    # crossed at rest_x, the pace of the whole motion stretched uniformly onto its limits
    paused = (np.abs(first) <= _STILL).all(axis=1) & (np.abs(second) <= _STILL).all(axis=1)
    cap[paused] = np.minimum(cap[paused], rest_x)
    return _Rows(alpha, beta, cap)


def _controls(rows: _Rows, i: int, x: float) -> tuple[float, float]:
    """The range of ``s''`` step ``i`` allows when it starts at ``x``."""
    alpha, beta = rows.alpha[i], rows.beta[i]
    bind = np.isfinite(alpha)
    if not bind.any():
        return -math.inf, math.inf
    return float(np.max(alpha[bind] + beta[bind] * x)), float(np.min(-alpha[bind] + beta[bind] * x))


def _backward(rows: _Rows, step: FloatArray, end: float) -> FloatArray:
    """The highest ``x`` at each grid point from which the next point, and so the end, is reachable."""
    reach = np.empty(rows.cap.size)
    reach[-1] = min(end, float(rows.cap[-1]))
    for i in range(step.size - 1, -1, -1):
        bind = np.isfinite(rows.alpha[i])
        alpha, beta, two = rows.alpha[i][bind], rows.beta[i][bind], 2.0 * step[i]
        # some s'' above every lower bound still lands at or below reach[i + 1]:
        #   alpha + beta x <= (reach - x) / two   ->   (beta + 1 / two) x <= reach / two - alpha
        slope, room = beta + 1.0 / two, reach[i + 1] / two - alpha
        with np.errstate(divide="ignore", invalid="ignore"):
            limited = np.where(slope > 0, room / slope, np.inf)
        best = min(float(rows.cap[i]), float(limited.min())) if limited.size else float(rows.cap[i])
        reach[i] = max(best, 0.0)
    return reach


def _forward(rows: _Rows, reach: FloatArray, step: FloatArray, start: float) -> FloatArray:
    """The fastest timing from ``start``: at each step the highest ``s''`` that keeps the end reachable."""
    x = np.empty(reach.size)
    x[0] = min(start, float(reach[0]))
    for i in range(step.size):
        low, high = _controls(rows, i, float(x[i]))
        two = 2.0 * step[i]
        u = min(high, (reach[i + 1] - x[i]) / two)
        x[i + 1] = min(max(x[i] + two * max(u, low), 0.0), reach[i + 1])
    return x


def fastest_timing(
    curve: PiecewisePolynomial, limits: JointLimits, s: FloatArray, slow: FloatArray | None = None, rest_x: float = 1.0
) -> GridTiming:
    """The time-optimal timing along ``curve`` on the grid ``s`` (path times), at rest at both
    ends of an open curve and the same at a loop's seam. ``slow`` (per grid point, >= 1) divides
    the velocity limits there, and its square the acceleration limits; ``rest_x`` is the ``x``
    at which a pause (no joint moving) is crossed."""
    rows = _rows(curve, limits, s, np.ones(s.size) if slow is None else slow, rest_x)
    step = np.diff(s)
    if not curve.periodic:
        x = _forward(rows, _backward(rows, step, 0.0), step, 0.0)
    else:  # round the seam: the start's reach is the end's, and the start's speed the end's
        reach = _backward(rows, step, float(rows.cap[-1]))
        reach = _backward(rows, step, float(reach[0]))
        start = float(reach[0])
        for _ in range(30):
            x = _forward(rows, reach, step, start)
            if x[-1] >= start * (1 - 1e-12):
                break
            start = float(x[-1])
        x[-1] = x[0] = min(float(x[0]), float(x[-1]))
    rate = np.sqrt(x)
    with np.errstate(divide="ignore"):
        dt = 2.0 * step / (rate[:-1] + rate[1:])
    if not np.all(np.isfinite(dt)):
        raise LimitError("the path stands still between two grid points: it has no time-optimal timing")
    return GridTiming(s, x, np.concatenate([[0.0], np.cumsum(dt)]) + float(s[0]))


def path_time(t: FloatArray, s: FloatArray, periodic: bool) -> PiecewisePolynomial:
    """``s(t)``: the C2 cubic spline through the path times ``s`` at the times ``t``, at rest at
    both ends of an open path (as :func:`fastest_timing` leaves it), or periodic for a loop (its path
    time growing by one period a period). A motion file's ``[timing]`` table is these two arrays."""
    if not periodic:
        return interpolate(t, s, "clamped", end_velocities_rad_s=(np.zeros(1), np.zeros(1)))
    slope = (s[-1] - s[0]) / (t[-1] - t[0])
    offset = interpolate(t[:-1], s[:-1] - slope * (t[:-1] - t[0]), "natural", periodic=True, period_s=t[-1] - t[0])
    coeffs = offset.coeffs.copy()
    coeffs[0] += slope * (offset.breakpoints_s[:-1] - t[0])[:, None]
    coeffs[1] += slope
    return PiecewisePolynomial(offset.breakpoints_s, coeffs, periodic=False)


def compose(curve: PiecewisePolynomial, timing: PiecewisePolynomial, periodic: bool) -> PiecewisePolynomial:
    """``curve(timing(t))`` exactly: each piece of ``timing`` maps into one piece of ``curve``
    (its breakpoints land on ``curve``'s), so each is a polynomial of their degrees' product."""
    b = curve.breakpoints_s
    starts = timing.coeffs[0, :, 0]
    piece = np.clip(
        np.searchsorted(b, starts + 1e-12 * max(1.0, float(np.abs(b).max())), side="right") - 1, 0, b.size - 2
    )
    inner = timing.coeffs[:, :, 0].copy()  # (4, segments): the path's local time along each piece
    inner[0] -= b[piece]
    order = curve.order
    power = np.zeros((order * (inner.shape[0] - 1) + 1, inner.shape[1]))
    power[0] = 1.0
    result = np.zeros((power.shape[0], inner.shape[1], curve.joints))
    degree = 0
    for m in range(order + 1):
        result += power[:, :, None] * curve.coeffs[m, piece, :][None, :, :]
        if m < order:  # the next power of the inner polynomial
            grown = np.zeros_like(power)
            for k in range(inner.shape[0]):
                grown[k : k + degree + 1] += inner[k][None, :] * power[: degree + 1]
            power, degree = grown, degree + inner.shape[0] - 1
    return PiecewisePolynomial(timing.breakpoints_s, result, periodic)


@dataclass(frozen=True, eq=False)
class TimedPath:
    """A path's retiming: the motion, its exact check, ``s(t)`` as the table
    :func:`path_time` builds it from, and the times at which the path's own breakpoints (its
    keyframes) are reached."""

    curve: PiecewisePolynomial
    report: LimitReport
    table_t_s: FloatArray  # s(t) as path_time(table_t_s, table_path_s) builds it: a file's [timing]
    table_path_s: FloatArray
    breakpoint_times_s: FloatArray
    rounds: int


def grid_size(curve: PiecewisePolynomial) -> int:
    """Grid points per segment: 16 for a short motion, fewer for a long one (about 400 in all, at
    least 4 a segment): finer grids come closer to the optimum and cost more to check."""
    return int(np.clip(_GRID_POINTS // max(curve.segments, 1), 4, 16))


def _sampled_need(curve: PiecewisePolynomial, limits: JointLimits) -> FloatArray:
    """:meth:`LimitReport.segment_stretch` from samples (a few inside each segment, and its ends): what the rounds go
    by, at a fraction of the exact check's cost; the exact check has the last word."""
    b = curve.breakpoints_s
    t = b[:-1, None] + np.diff(b)[:, None] * _SAMPLES[None, :]
    order = min(curve.order, 3)
    values = curve.evaluate(t.ravel(), tuple(range(1, order + 1)))
    shape = (*t.shape, curve.joints)
    velocity = values[0].reshape(shape)
    acceleration = values[1].reshape(shape) if order >= 2 else np.zeros(shape)
    jerk = values[2].reshape(shape) if order >= 3 else None
    result: FloatArray = stretch_needed(velocity, acceleration, jerk, limits).max(axis=(1, 2))
    return result


def _stretched(curve: PiecewisePolynomial, found: GridTiming, factor: float) -> tuple[FloatArray, PiecewisePolynomial]:
    """The timing's times stretched by ``factor``, and the motion on them, built as a file's
    [timing] table rebuilds it."""
    t = found.t[0] + (found.t - found.t[0]) * factor
    return t, compose(curve, path_time(t, found.s, curve.periodic), curve.periodic)


def retime_path(curve: PiecewisePolynomial, limits: JointLimits, per_segment: int | None = None) -> TimedPath:
    """The fastest timing found of ``curve``'s path within ``limits``; it passes the exact check.

    ``per_segment`` grid points a segment of ``curve`` (default :func:`grid_size`). The rounds
    judge each timing by samples; the one kept is judged exactly, and stretched by what the
    exact check finds over. Raises LimitError when the path itself leaves a position limit (no
    timing cures that).
    """
    per = grid_size(curve) if per_segment is None else int(per_segment)
    s = grid_of(curve, per)
    uniform = float(_sampled_need(curve, limits).max())
    if not uniform > 0:
        raise LimitError("no joint moves: there is nothing to time")
    rest_x = 1.0 / uniform**2  # pauses keep their length as uniform scaling would stretch it
    slow = np.ones(s.size)
    best: tuple[float, GridTiming] | None = None
    rounds = stale = 0
    for rounds in range(1, _TIGHTEN_ROUNDS + 1):  # noqa: B007 - returned
        found = fastest_timing(curve, limits, s, slow, rest_x)
        timed = compose(curve, path_time(found.t, found.s, curve.periodic), curve.periodic)
        need = _sampled_need(timed, limits)
        worst = max(float(need.max()), 1.0)
        duration = timed.duration_s * worst
        if best is None or duration < best[0]:
            best, stale = (duration, found), 0
        else:
            stale += 1
        if worst <= 1.0 or stale >= 2:
            break
        # a breach inside the piece between grid points i and i + 1: tighten both by it
        over = np.maximum(need, 1.0)
        slow[:-1] = np.maximum(slow[:-1], slow[:-1] * over)
        slow[1:] = np.maximum(slow[1:], slow[1:] * over)
    assert best is not None
    duration, found = best
    # what the rounds left (by samples, and a thousandth for what they may miss), and the
    # margin: one uniform stretch, exact for any curve; judged exactly, once more if need be
    factor = duration / float(found.t[-1] - found.t[0]) * (1 + _SAMPLING_ALLOWANCE) * (1 + RETIME_MARGIN)
    for _ in range(3):
        t, timed = _stretched(curve, found, factor)
        report = check_limits(timed, limits)
        if report.ok:
            return TimedPath(timed, report, t, found.s, t[::per], rounds)
        factor *= float(report.segment_stretch(limits).max()) * (1 + RETIME_MARGIN)
        if not np.isfinite(factor) or any(v.quantity == "position" for v in report.violations):
            break
    raise LimitError(f"the path itself breaks a limit, which no timing cures: {report.violations[0]}")
