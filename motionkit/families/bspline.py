"""Cubic B-splines on the keyframe times: approximating (keyframes as control points) and
interpolating (control points solved so the curve passes through the keyframes).

Each segment's four non-zero basis functions, written as polynomials, form that segment's basis
matrix ``M_i``; the curve is then ``U^T M_i B_i`` like every other cubic. On uniform knots every
``M_i`` is the classic :data:`~motionkit.families.basis.UNIFORM_BSPLINE`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.families.basis import from_basis
from motionkit.families.cubic import not_a_knot
from motionkit.families.keyframes import Keyframes


def segment_basis(knots: FloatArray, origin: FloatArray, h: FloatArray) -> FloatArray:
    """Basis matrices of cubic B-spline segments, shape (segments, 4, 4).

    ``knots`` (segments, 6): the knots ``K[j-2] .. K[j+3]`` around the knot span
    ``[K[j], K[j+1])`` that holds the segment; ``origin`` and ``h`` (segments,): where the
    segment starts and how long it is (a segment may be part of a longer span). Entry
    ``[s, k, r]`` is the ``u**k`` coefficient, ``u = (t - origin) / h``, of the basis function
    weighting the segment's ``r``-th control point. Cox-de Boor recursion (de Boor 1972), run on
    polynomial coefficients instead of numbers; a zero-length knot interval contributes nothing.
    """
    segments = knots.shape[0]
    # polynomials in x = t - origin, coefficients lowest power first, shape (segments, 4)
    basis = [np.zeros((segments, 4))]
    basis[0][:, 0] = 1.0

    def left(i: int) -> tuple[FloatArray, float]:  # t - K[j+1-i] = x + (origin - K[j+1-i])
        return origin - knots[:, 3 - i], 1.0

    def right(i: int) -> tuple[FloatArray, float]:  # K[j+i] - t = (K[j+i] - origin) - x
        return knots[:, 2 + i] - origin, -1.0

    def times_linear(poly: FloatArray, line: tuple[FloatArray, float]) -> FloatArray:
        constant, slope = line
        out = poly * constant[:, None]
        out[:, 1:] += slope * poly[:, :-1]
        return out

    for degree in range(1, 4):
        saved = np.zeros((segments, 4))
        for r in range(degree):
            width = knots[:, 3 + r] - knots[:, 3 - degree + r]
            safe = np.where(width > 0, width, 1.0)
            temp = np.where((width > 0)[:, None], basis[r] / safe[:, None], 0.0)
            basis[r] = saved + times_linear(temp, right(r + 1))
            saved = times_linear(temp, left(degree - r))
        basis.append(saved)
    stacked = np.stack(basis, axis=2)  # (segments, power, function)
    return stacked * (h[:, None] ** np.arange(4))[:, :, None]


def _periodic_knots(keys: Keyframes) -> FloatArray:
    """Knots ``t[s-2] .. t[s+3]`` around every segment of a loop, repeating with the period."""
    segments = keys.segments
    index = np.arange(segments)[:, None] + np.arange(-2, 4)[None, :]
    laps, wrapped = np.divmod(index, segments)
    period = keys.times_s[-1] - keys.times_s[0]
    knots: FloatArray = keys.times_s[wrapped] + laps * period
    return knots


def _periodic_basis(keys: Keyframes) -> tuple[FloatArray, NDArray[np.intp]]:
    """Basis matrices of a loop and which control point (of the distinct keyframes) each weights."""
    segments = keys.segments
    matrices = segment_basis(_periodic_knots(keys), keys.times_s[:-1], keys.durations_s)
    controls = (np.arange(segments)[:, None] + np.arange(-1, 3)[None, :]) % segments
    return matrices, controls


def _compile(
    keys: Keyframes, matrices: FloatArray, controls: NDArray[np.intp], points: FloatArray
) -> PiecewisePolynomial:
    return from_basis(keys.times_s, matrices, points[controls], keys.periodic)


def bspline(keys: Keyframes) -> PiecewisePolynomial:
    """Cubic B-spline with the keyframes as control points. Approximating; C2.

    Knots sit at the keyframe times, so the curve is near each pose around its time but does
    not pass through interior keyframes. An open curve gets one phantom control point beyond
    each end, placed so that it starts exactly at the first pose and ends at the last. A loop
    wraps its control points round the seam and passes through none in general.
    """
    if keys.periodic:
        matrices, controls = _periodic_basis(keys)
        return _compile(keys, matrices, controls, keys.poses_rad[:-1])
    n, h, times = keys.count, keys.durations_s, keys.times_s
    # three knots beyond each end, spaced like the end segments
    ext = np.concatenate([times[0] - h[0] * np.arange(3, 0, -1), times, times[-1] + h[-1] * np.arange(1, 4)])
    seg = np.arange(n - 1)
    knots = ext[seg[:, None] + np.arange(1, 7)[None, :]]
    matrices = segment_basis(knots, times[:-1], h)
    controls = seg[:, None] + np.arange(4)[None, :]  # into [phantom, p0 .. p_{n-1}, phantom]
    points = np.concatenate([keys.poses_rad[:1], keys.poses_rad, keys.poses_rad[-1:]])
    start = matrices[0, 0]  # basis values at the first keyframe
    points[0] = (points[1] - start[1] * points[1] - start[2] * points[2] - start[3] * points[3]) / start[0]
    end = matrices[-1].sum(axis=0)  # basis values at the last keyframe
    points[-1] = (points[-2] - end[0] * points[-4] - end[1] * points[-3] - end[2] * points[-2]) / end[3]
    return _compile(keys, matrices, controls, points)


def bspline_interpolating(keys: Keyframes) -> PiecewisePolynomial:
    """Cubic B-spline whose control points are solved to pass through every keyframe. C2.

    Open curves use the knot vector of de Boor's not-a-knot condition (as scipy's
    ``make_interp_spline(k=3)``): the end knots fourfold, no knot at the second and the
    second-to-last keyframe. Loops use periodic knots at the keyframes. The collocation system
    is solved densely: fine to a few thousand keyframes. Fewer than 4 keyframes on an open
    curve give the parabola or line through them.
    """
    if keys.periodic:
        matrices, controls = _periodic_basis(keys)
        count = keys.segments
        collocation = np.zeros((count, count))
        rows = np.broadcast_to(np.arange(count)[:, None], controls.shape)
        np.add.at(collocation, (rows, controls), matrices[:, 0, :])
        points = np.asarray(np.linalg.solve(collocation, keys.poses_rad[:-1]), dtype=np.float64)
        return _compile(keys, matrices, controls, points)
    n, times = keys.count, keys.times_s
    if n < 4:
        return not_a_knot(keys)
    vector = np.concatenate([np.repeat(times[0], 4), times[2:-2], np.repeat(times[-1], 4)])
    seg = np.arange(n - 1)
    span = np.clip(np.searchsorted(vector, times[:-1], side="right") - 1, 3, n - 1)
    knots = vector[span[:, None] + np.arange(-2, 4)[None, :]]
    matrices = segment_basis(knots, times[:-1], keys.durations_s)
    controls = span[:, None] - 3 + np.arange(4)[None, :]
    collocation = np.zeros((n, n))
    collocation[seg[:, None], controls] = matrices[:, 0, :]
    collocation[n - 1, controls[-1]] = matrices[-1].sum(axis=0)
    points = np.asarray(np.linalg.solve(collocation, keys.poses_rad), dtype=np.float64)
    return _compile(keys, matrices, controls, points)
