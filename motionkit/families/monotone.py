"""Monotone cubic interpolation (Fritsch-Carlson, in the PCHIP form of Fritsch & Butland).

Tangents are a weighted harmonic mean of the neighbouring chord velocities, zero where those
change sign, so each segment stays between its two keyframes: no overshoot, ever. That makes it
the remedy when another family swings a joint past its position limit.
"""

from __future__ import annotations

import numpy as np

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.families.basis import hermite_through
from motionkit.families.keyframes import Keyframes


def _harmonic_tangents(h_left: FloatArray, h_right: FloatArray, d_left: FloatArray, d_right: FloatArray) -> FloatArray:
    """Fritsch-Butland weighted harmonic mean; 0 at extrema and flat chords."""
    w1 = (2.0 * h_right + h_left)[:, None]
    w2 = (h_right + 2.0 * h_left)[:, None]
    same_sign = (np.sign(d_left) == np.sign(d_right)) & (d_left != 0) & (d_right != 0)
    safe_left = np.where(same_sign, d_left, 1.0)
    safe_right = np.where(same_sign, d_right, 1.0)
    mean = (w1 + w2) / (w1 / safe_left + w2 / safe_right)
    return np.where(same_sign, mean, 0.0)


def _end_tangent(h0: float, h1: float, d0: FloatArray, d1: FloatArray) -> FloatArray:
    """One-sided three-point tangent, limited to keep the end segment monotone."""
    d = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
    wrong_sign = np.sign(d) != np.sign(d0)
    too_steep = (np.sign(d0) != np.sign(d1)) & (np.abs(d) > 3.0 * np.abs(d0))
    return np.where(wrong_sign, 0.0, np.where(too_steep, 3.0 * d0, d))


def monotone(keys: Keyframes) -> PiecewisePolynomial:
    """Monotone cubic (PCHIP). Interpolating; C1; never overshoots a keyframe."""
    h, delta = keys.durations_s, keys.chord_velocities
    if not keys.periodic and keys.count == 2:
        return hermite_through(keys, np.concatenate([delta, delta]))
    h_left, h_right, d_left, d_right = keys.around()
    if keys.periodic:
        return hermite_through(keys, _harmonic_tangents(h_left, h_right, d_left, d_right))
    m = np.empty_like(keys.poses_rad)
    m[1:-1] = _harmonic_tangents(h_left[1:-1], h_right[1:-1], d_left[1:-1], d_right[1:-1])
    m[0] = _end_tangent(h[0], h[1], delta[0], delta[1])
    m[-1] = _end_tangent(h[-1], h[-2], delta[-1], delta[-2])
    return hermite_through(keys, m)
