"""Quintic Hermite: position, velocity and acceleration matched at every keyframe (C2).

Between two keyframes at rest (velocity and acceleration 0) each segment is the minimum-jerk
move ``p0 + (p1 - p0) (10 s^3 - 15 s^4 + 6 s^5)`` (Flash & Hogan, 1985).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.families.keyframes import Keyframes


def quintic_segments(keys: Keyframes, velocities: FloatArray, accelerations: FloatArray) -> PiecewisePolynomial:
    """Quintic Hermite coefficients from per-keyframe p, v, a, shape (keyframes, joints) each."""
    h = keys.durations_s[:, None]
    p0, p1 = keys.poses_rad[:-1], keys.poses_rad[1:]
    v0, v1 = velocities[:-1], velocities[1:]
    a0, a1 = accelerations[:-1], accelerations[1:]
    dp = p1 - p0
    c3 = (20.0 * dp - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h**2) / (2.0 * h**3)
    c4 = (-30.0 * dp + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h**2) / (2.0 * h**4)
    c5 = (12.0 * dp - 6.0 * (v1 + v0) * h + (a1 - a0) * h**2) / (2.0 * h**5)
    coeffs = np.stack([p0, v0, 0.5 * a0, c3, c4, c5])
    return PiecewisePolynomial(keys.times_s, coeffs, keys.periodic)


def quintic(
    keys: Keyframes,
    velocities_rad_s: ArrayLike | None = None,
    accelerations_rad_s2: ArrayLike | None = None,
) -> PiecewisePolynomial:
    """Quintic spline with continuous acceleration. Interpolating; C2.

    By default every keyframe takes the velocity and acceleration of the parabola through it
    and its two neighbours, and an open curve starts and ends at rest. Give
    ``velocities_rad_s`` / ``accelerations_rad_s2`` (broadcast to (keyframes, joints)) to set
    them; ``0`` for both stops at every keyframe with minimum-jerk segments.
    """
    h_left, h_right, d_left, d_right = keys.around()
    with np.errstate(invalid="ignore"):
        weight = (h_left + h_right)[:, None]
        velocities = (h_right[:, None] * d_left + h_left[:, None] * d_right) / weight
        accelerations = 2.0 * (d_right - d_left) / weight
    if not keys.periodic:
        velocities[[0, -1]] = 0.0
        accelerations[[0, -1]] = 0.0
    if velocities_rad_s is not None:
        velocities = keys.per_keyframe(velocities_rad_s, "velocities_rad_s")
    if accelerations_rad_s2 is not None:
        accelerations = keys.per_keyframe(accelerations_rad_s2, "accelerations_rad_s2")
    return quintic_segments(keys, velocities, accelerations)
