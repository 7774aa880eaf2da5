"""The lecture's matrix form of a cubic segment, ``P(u) = U^T M B``.

``u = (t - t_i) / h_i`` runs over [0, 1] on segment ``i``; ``U = (1, u, u^2, u^3)``; ``M`` is the
basis matrix (rows: powers of ``u``, lowest first; columns: geometry entries); ``B`` is the
geometry. Hermite, Bezier, Catmull-Rom and B-splines differ only in ``M`` and ``B``:

=============  ====================================  =====================================
family         geometry ``B`` of segment ``i``        basis ``M``
=============  ====================================  =====================================
Hermite        ``p_i, p_i+1, h v_i, h v_i+1``         :data:`HERMITE`
Bezier         ``p_i, P1, P2, p_i+1``                 :data:`BEZIER`
Catmull-Rom    ``p_i-1, p_i, p_i+1, p_i+2``           :data:`CATMULL_ROM` (uniform times)
B-spline       control points ``c_i-1 .. c_i+2``      :data:`UNIFORM_BSPLINE` (uniform knots)
=============  ====================================  =====================================

On non-uniform keyframe times Catmull-Rom becomes Hermite with tangents weighted by the
neighbouring durations, and a B-spline gets one basis matrix per segment from its knots
(:func:`motionkit.families.bspline.segment_basis`); both still go through :func:`from_basis`.
"""

from __future__ import annotations

import numpy as np

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.families.keyframes import Keyframes

HERMITE = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [-3.0, 3.0, -2.0, -1.0],
        [2.0, -2.0, 1.0, 1.0],
    ]
)
BEZIER = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],
        [-3.0, 3.0, 0.0, 0.0],
        [3.0, -6.0, 3.0, 0.0],
        [-1.0, 3.0, -3.0, 1.0],
    ]
)
CATMULL_ROM = 0.5 * np.array(
    [
        [0.0, 2.0, 0.0, 0.0],
        [-1.0, 0.0, 1.0, 0.0],
        [2.0, -5.0, 4.0, -1.0],
        [-1.0, 3.0, -3.0, 1.0],
    ]
)
UNIFORM_BSPLINE = (
    np.array(
        [
            [1.0, 4.0, 1.0, 0.0],
            [-3.0, 0.0, 3.0, 0.0],
            [3.0, -6.0, 3.0, 0.0],
            [-1.0, 3.0, -3.0, 1.0],
        ]
    )
    / 6.0
)


def from_basis(
    breakpoints_s: FloatArray, basis: FloatArray, geometry: FloatArray, periodic: bool
) -> PiecewisePolynomial:
    """Compile ``U^T M B`` per segment into a :class:`PiecewisePolynomial`.

    Parameters
    ----------
    breakpoints_s : (segments + 1,)
    basis : (4, 4), shared, or (segments, 4, 4), one matrix per segment
    geometry : (segments, 4, joints)
    """
    if basis.ndim == 2:
        normalised = np.einsum("kg,sgj->ksj", basis, geometry)
    else:
        normalised = np.einsum("skg,sgj->ksj", basis, geometry)
    h = np.diff(breakpoints_s)
    # u = (t - t_i) / h turns the u**k coefficient into one of (t - t_i)**k by dividing by h**k
    scale = h[None, :] ** -np.arange(normalised.shape[0], dtype=np.float64)[:, None]
    return PiecewisePolynomial(breakpoints_s, normalised * scale[:, :, None], periodic)


def hermite_segments(keys: Keyframes, leaving: FloatArray, arriving: FloatArray) -> PiecewisePolynomial:
    """Cubic Hermite through the keyframes.

    ``leaving[i]`` is the velocity with which segment ``i`` leaves keyframe ``i``;
    ``arriving[i]`` the one with which it reaches keyframe ``i + 1``; both (segments, joints),
    rad/s. Equal leaving and arriving velocities at a keyframe make the curve C1 there.
    """
    h = keys.durations_s[:, None]
    geometry = np.stack([keys.poses_rad[:-1], keys.poses_rad[1:], h * leaving, h * arriving], axis=1)
    return from_basis(keys.times_s, HERMITE, geometry, keys.periodic)


def hermite_through(keys: Keyframes, velocities: FloatArray) -> PiecewisePolynomial:
    """Cubic Hermite with one velocity per keyframe, shape (keyframes, joints): C1 everywhere."""
    return hermite_segments(keys, velocities[:-1], velocities[1:])
