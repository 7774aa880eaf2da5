"""Local families: each segment depends on a few neighbouring keyframes only.

Each of these computes tangents (or control points) and hands them to the matrix form in
:mod:`motionkit.families.basis`; blended parabolas build their cubic from its construction.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import KeyframeError
from motionkit.families.basis import BEZIER, from_basis, hermite_segments, hermite_through
from motionkit.families.keyframes import Keyframes


def linear(keys: Keyframes) -> PiecewisePolynomial:
    """Straight segments between keyframes. Interpolating; C0 (velocity jumps at every knot)."""
    coeffs = np.stack([keys.poses_rad[:-1], keys.chord_velocities])
    return PiecewisePolynomial(keys.times_s, coeffs, keys.periodic)


def hermite(keys: Keyframes, velocities_rad_s: ArrayLike) -> PiecewisePolynomial:
    """Cubic Hermite with the velocity at every keyframe given. Interpolating; C1.

    ``velocities_rad_s``: (keyframes, joints), or anything that broadcasts to it.
    """
    return hermite_through(keys, keys.per_keyframe(velocities_rad_s, "velocities_rad_s"))


def kochanek_bartels_tangents(
    keys: Keyframes, tension: ArrayLike, continuity: ArrayLike, bias: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Leaving and arriving tangents per keyframe, shape (keyframes, joints) each.

    The non-uniform form weights each neighbouring chord velocity by the *other* segment's
    duration (as the ``splines`` package does), so on uniform times it reduces to the classic
    Kochanek-Bartels (1984) formulas. An open curve's end tangents make the second derivative
    zero there ("natural" ends); TCB values at its first and last keyframe have no effect.
    """
    t = keys.per_keyframe(tension, "tension")
    c = keys.per_keyframe(continuity, "continuity")
    b = keys.per_keyframe(bias, "bias")
    h_left, h_right, d_left, d_right = keys.around()
    hl, hr = h_left[:, None], h_right[:, None]
    with np.errstate(invalid="ignore"):
        weight = hl + hr
        leaving = ((1 - t) * (1 + c) * (1 + b) * hr * d_left + (1 - t) * (1 - c) * (1 - b) * hl * d_right) / weight
        arriving = ((1 - t) * (1 - c) * (1 + b) * hr * d_left + (1 - t) * (1 + c) * (1 - b) * hl * d_right) / weight
    if not keys.periodic:
        delta = keys.chord_velocities
        if keys.count == 2:
            leaving[0] = arriving[-1] = delta[0]
        else:
            leaving[0] = 1.5 * delta[0] - 0.5 * arriving[1]
            arriving[-1] = 1.5 * delta[-1] - 0.5 * leaving[-2]
    return leaving, arriving


def kochanek_bartels(
    keys: Keyframes, tension: ArrayLike = 0.0, continuity: ArrayLike = 0.0, bias: ArrayLike = 0.0
) -> PiecewisePolynomial:
    """Kochanek-Bartels (TCB) spline. Interpolating; C1 where continuity is 0, C0 elsewhere.

    ``tension``, ``continuity``, ``bias``: a scalar, or one value per keyframe (or per
    keyframe and joint). Tension 1 stops at the keyframe; bias leans the tangent towards the
    previous (+1) or the next (-1) segment; continuity != 0 makes incoming and outgoing tangents
    differ, so the velocity jumps there by design.
    """
    leaving, arriving = kochanek_bartels_tangents(keys, tension, continuity, bias)
    return hermite_segments(keys, leaving[:-1], arriving[1:])


def catmull_rom(keys: Keyframes, tension: float = 0.0) -> PiecewisePolynomial:
    """Catmull-Rom (cardinal with ``tension``) spline. Interpolating; C1.

    Tangent at a keyframe: ``(1 - tension)`` times the duration-weighted mean of the two
    neighbouring chord velocities (the derivative of the parabola through the three keyframes).
    Open ends are natural (zero acceleration). On uniform times and tension 0 this is the
    classic basis matrix :data:`~motionkit.families.basis.CATMULL_ROM`.
    """
    return kochanek_bartels(keys, tension=tension)


def _no_overshoot(keys: Keyframes, tangents: FloatArray) -> FloatArray:
    """Limit tangents so every Bezier handle stays between its segment's end poses.

    A handle at ``p_i + h m_i / 3`` lies inside its segment's range when ``m_i`` has the
    chord's sign and ``|m_i| <= 3 |delta|``; by the convex-hull property the segment then never
    leaves that range. At a local extremum (chords of opposite sign) the tangent becomes 0.
    """
    _, _, d_left, d_right = keys.around()
    m = tangents.copy()
    for delta in (d_left, d_right):
        known = ~np.isnan(delta)
        m = np.where(known & (m * np.nan_to_num(delta) <= 0), 0.0, m)
        cap = 3.0 * np.abs(np.nan_to_num(delta))
        m = np.where(known & (np.abs(m) > cap), np.sign(m) * cap, m)
    return m


def bezier(keys: Keyframes, handles_rad: ArrayLike | None = None, clamp_overshoot: bool = False) -> PiecewisePolynomial:
    """Cubic Bezier segments. Interpolating (the end control points are the keyframes).

    ``handles_rad``: the two inner control points of every segment, shape
    (segments, 2, joints), absolute joint angles; the curve is then as smooth as the handles
    make it (measure it with :func:`motionkit.continuity_report`). Without handles they are
    placed automatically at a third of each segment along the Catmull-Rom tangent (C1), and
    ``clamp_overshoot=True`` shortens them so no segment leaves the range of its two keyframes.
    """
    poses = keys.poses_rad
    if handles_rad is not None:
        if clamp_overshoot:
            raise KeyframeError("clamp_overshoot applies to automatic handles; drop it or handles_rad")
        handles = np.asarray(handles_rad, dtype=np.float64)
        if handles.ndim == 2 and keys.joints == 1:
            handles = handles[:, :, None]
        expected = (keys.segments, 2, keys.joints)
        if handles.shape != expected:
            raise KeyframeError(f"handles_rad must have shape {expected}, got {handles.shape}")
        if not np.all(np.isfinite(handles)):
            raise KeyframeError("handles_rad must be finite")
        geometry = np.stack([poses[:-1], handles[:, 0], handles[:, 1], poses[1:]], axis=1)
        return from_basis(keys.times_s, BEZIER, geometry, keys.periodic)
    leaving, arriving = kochanek_bartels_tangents(keys, 0.0, 0.0, 0.0)
    tangents = np.concatenate([leaving[:-1], arriving[-1:]])
    if clamp_overshoot:
        tangents = _no_overshoot(keys, tangents)
    reach = keys.durations_s[:, None] / 3.0
    geometry = np.stack(
        [poses[:-1], poses[:-1] + reach * tangents[:-1], poses[1:] - reach * tangents[1:], poses[1:]],
        axis=1,
    )
    return from_basis(keys.times_s, BEZIER, geometry, keys.periodic)


def blended_parabolas(keys: Keyframes) -> PiecewisePolynomial:
    """Overlapping parabolas blended linearly (Overhauser). Interpolating; C1.

    On segment ``i`` the parabola through keyframes ``i-1, i, i+1`` fades into the one through
    ``i, i+1, i+2``. At the ends of an open curve the one parabola there is used alone. The
    tangents it produces equal Catmull-Rom's; only the end segments differ.
    """
    h_left, h_right, d_left, d_right = keys.around()
    with np.errstate(invalid="ignore"):
        curvature = (d_right - d_left) / (h_left + h_right)[:, None]  # half the 2nd derivative
    if not keys.periodic:
        if keys.count == 2:
            curvature[:] = 0.0
        else:
            curvature[0], curvature[-1] = curvature[1], curvature[-2]
    h = keys.durations_s[:, None]
    a2, b2 = curvature[:-1], curvature[1:]
    coeffs = np.stack([keys.poses_rad[:-1], keys.chord_velocities - a2 * h, 2.0 * a2 - b2, (b2 - a2) / h])
    return PiecewisePolynomial(keys.times_s, coeffs, keys.periodic)
