"""Interpolating polynomials through several keyframes: Lagrange (global) and the four-point form.

Both are kept from the lecture for what they teach; the continuity report says what they give:
the global polynomial is smooth but swings between keyframes (Runge), the four-point form is
local but only C0.
"""

from __future__ import annotations

import numpy as np

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import KeyframeError
from motionkit.families.keyframes import Keyframes

# Beyond this, a global polynomial through keyframes of a robot motion is never what was meant:
# its swings between keyframes grow without bound and its coefficients lose precision.
LAGRANGE_MAX_KEYFRAMES = 12


def taylor_at(nodes: FloatArray, values: FloatArray, centres: FloatArray) -> FloatArray:
    """Coefficients in powers of ``(t - centre)`` of the polynomial through ``(nodes, values)``.

    ``nodes`` (segments, m), ``values`` (segments, m, joints), ``centres`` (segments,).
    Newton divided differences, then a Horner shift to each centre. Returns (m, segments, joints).
    """
    m = nodes.shape[1]
    diffs = values.copy()
    for k in range(1, m):
        gaps = (nodes[:, k:] - nodes[:, : m - k])[:, :, None]
        diffs[:, k:] = (diffs[:, k:] - diffs[:, k - 1 : m - 1]) / gaps
    taylor = np.zeros_like(values)
    taylor[:, 0] = diffs[:, m - 1]
    for k in range(m - 2, -1, -1):
        # taylor * (t - x_k) + d_k, with (t - x_k) = (t - centre) + (centre - x_k)
        shift = (centres - nodes[:, k])[:, None, None]
        shifted = shift * taylor
        shifted[:, 1:] += taylor[:, :-1]
        shifted[:, 0] += diffs[:, k]
        taylor = shifted
    result: FloatArray = taylor.transpose(1, 0, 2)
    return result


def lagrange(keys: Keyframes) -> PiecewisePolynomial:
    """One polynomial of degree keyframes-1 through every keyframe. Interpolating; C-infinity
    inside its span, but it cannot close a loop and oscillates between keyframes (Runge).
    """
    if keys.periodic:
        raise KeyframeError("lagrange is one global polynomial and cannot close a loop; use natural")
    if keys.count > LAGRANGE_MAX_KEYFRAMES:
        raise KeyframeError(
            f"lagrange takes at most {LAGRANGE_MAX_KEYFRAMES} keyframes (got {keys.count}): a "
            "polynomial of that degree swings far between keyframes; use natural or monotone"
        )
    # For each segment, the Newton form takes the nodes nearest its start first (its own
    # keyframe exactly first), which keeps the shift to that start accurate.
    relative = keys.times_s[None, :] - keys.times_s[:-1, None]  # (segments, keyframes)
    order = np.argsort(np.abs(relative) + 1e-300 * np.arange(keys.count), axis=1, kind="stable")
    nodes = np.take_along_axis(relative, order, axis=1)
    values = keys.poses_rad[order]  # (segments, keyframes, joints)
    coeffs = taylor_at(nodes, values, np.zeros(keys.segments))
    return PiecewisePolynomial(keys.times_s, coeffs, periodic=False)


def four_point(keys: Keyframes) -> PiecewisePolynomial:
    """On each segment, the cubic through the keyframes before, at both ends of, and after it.

    Interpolating; C0: the velocity jumps at keyframes, because neighbouring segments use
    different cubics. Open ends use the first / last four keyframes; loops wrap.
    """
    n, segments = keys.count, keys.segments
    seg = np.arange(segments)
    if keys.periodic:
        index = seg[:, None] + np.arange(-1, 3)[None, :]
        laps, wrapped = np.divmod(index, segments)
        nodes = keys.times_s[wrapped] + laps * keys.durations_s.sum()
        values = keys.poses_rad[wrapped]
    else:
        width = min(4, n)
        first = np.clip(seg - 1, 0, n - width)
        index = first[:, None] + np.arange(width)[None, :]
        nodes, values = keys.times_s[index], keys.poses_rad[index]
    coeffs = taylor_at(nodes - keys.times_s[:-1, None], values, np.zeros(segments))
    return PiecewisePolynomial(keys.times_s, coeffs, keys.periodic)
