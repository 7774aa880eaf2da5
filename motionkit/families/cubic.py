"""Global C2 cubic splines: natural, clamped, not-a-knot and periodic.

All four solve one tridiagonal system for the keyframe velocities ``m`` (the slope form used
by de Boor's *A Practical Guide to Splines*, ch. IV, and by scipy's CubicSpline), then hand
them to cubic Hermite. Interior rows enforce a continuous second derivative::

    h_i m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_{i-1} m_{i+1} = 3 (h_i delta_{i-1} + h_{i-1} delta_i)

and each variant differs only in its first and last rows (or, for a loop, in wrapping them).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import KeyframeError
from motionkit.families.basis import hermite_through
from motionkit.families.keyframes import Keyframes


def solve_tridiagonal(sub: FloatArray, diag: FloatArray, sup: FloatArray, rhs: FloatArray) -> FloatArray:
    """Thomas algorithm, vectorised over the right-hand sides' columns.

    Row ``i`` reads ``sub[i] x[i-1] + diag[i] x[i] + sup[i] x[i+1] = rhs[i]`` (``sub[0]`` and
    ``sup[-1]`` unused). No pivoting: spline systems keep the eliminated diagonal positive.
    """
    n = diag.size
    sub_l, diag_l, sup_l = sub.tolist(), diag.tolist(), sup.tolist()
    ratio = [0.0] * n
    forward = np.empty_like(rhs)
    ratio[0] = sup_l[0] / diag_l[0]
    forward[0] = rhs[0] / diag_l[0]
    for i in range(1, n):
        pivot = diag_l[i] - sub_l[i] * ratio[i - 1]
        ratio[i] = sup_l[i] / pivot if i < n - 1 else 0.0
        forward[i] = (rhs[i] - sub_l[i] * forward[i - 1]) / pivot
    x = np.empty_like(rhs)
    x[-1] = forward[-1]
    for i in range(n - 2, -1, -1):
        x[i] = forward[i] - ratio[i] * x[i + 1]
    return x


def solve_cyclic_tridiagonal(sub: FloatArray, diag: FloatArray, sup: FloatArray, rhs: FloatArray) -> FloatArray:
    """Tridiagonal with wrap-around corners: ``sub[0]`` multiplies ``x[-1]``, ``sup[-1]`` ``x[0]``.

    Sherman-Morrison on top of :func:`solve_tridiagonal` (Numerical Recipes, 3rd ed., 2.7.2);
    systems of 3 rows or fewer, where the corners fall on the band, are solved directly.
    """
    n = diag.size
    if n <= 3:
        dense = np.zeros((n, n))
        for i in range(n):
            dense[i, i] += diag[i]
            dense[i, (i - 1) % n] += sub[i]
            dense[i, (i + 1) % n] += sup[i]
        return np.asarray(np.linalg.solve(dense, rhs), dtype=np.float64)
    alpha, beta = float(sup[-1]), float(sub[0])  # A[n-1, 0] and A[0, n-1]
    gamma = -float(diag[0])
    diag_mod = diag.copy()
    diag_mod[0] -= gamma
    diag_mod[-1] -= alpha * beta / gamma
    x = solve_tridiagonal(sub, diag_mod, sup, rhs)
    u = np.zeros((n, 1))
    u[0, 0], u[-1, 0] = gamma, alpha
    z = solve_tridiagonal(sub, diag_mod, sup, u)[:, 0]
    factor = (x[0] + beta * x[-1] / gamma) / (1.0 + z[0] + beta * z[-1] / gamma)
    result: FloatArray = x - np.outer(z, factor)
    return result


def _interior_rows(keys: Keyframes) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The C2 rows for every keyframe (wrapping round a loop); ends are NaN for open curves."""
    h_left, h_right, d_left, d_right = keys.around()
    with np.errstate(invalid="ignore"):
        rhs = 3.0 * (h_right[:, None] * d_left + h_left[:, None] * d_right)
        return h_right.copy(), 2.0 * (h_left + h_right), h_left.copy(), rhs


def _parabola_velocities(keys: Keyframes) -> FloatArray:
    """Velocities at the three keyframes of the one parabola through them."""
    (h0, h1), (d0, d1) = keys.durations_s, keys.chord_velocities
    half_acc = (d1 - d0) / (h0 + h1)
    return np.stack([d0 - half_acc * h0, d0 + half_acc * h0, d1 + half_acc * h1])


def _straight(keys: Keyframes) -> PiecewisePolynomial:
    delta = keys.chord_velocities
    return hermite_through(keys, np.concatenate([delta, delta]))


def _periodic(keys: Keyframes) -> PiecewisePolynomial:
    sub, diag, sup, rhs = (row[:-1] for row in _interior_rows(keys))
    m = solve_cyclic_tridiagonal(sub, diag, sup, rhs)
    return hermite_through(keys, np.concatenate([m, m[:1]]))


def natural(keys: Keyframes) -> PiecewisePolynomial:
    """Natural cubic spline: zero acceleration at both ends. Interpolating; C2.

    With ``periodic=True`` the end conditions give way to periodicity (the periodic spline).
    """
    if keys.periodic:
        return _periodic(keys)
    sub, diag, sup, rhs = _interior_rows(keys)
    delta = keys.chord_velocities
    diag[0], sup[0], rhs[0] = 2.0, 1.0, 3.0 * delta[0]
    diag[-1], sub[-1], rhs[-1] = 2.0, 1.0, 3.0 * delta[-1]
    return hermite_through(keys, solve_tridiagonal(sub, diag, sup, rhs))


def clamped(keys: Keyframes, end_velocities_rad_s: ArrayLike | None = None) -> PiecewisePolynomial:
    """Clamped cubic spline: given velocities at both ends (default: start and end at rest).

    ``end_velocities_rad_s``: a pair (start, end), each a scalar or one value per joint.
    Interpolating; C2.
    """
    if keys.periodic:
        if end_velocities_rad_s is not None:
            raise KeyframeError("end_velocities_rad_s has no meaning for a periodic curve")
        return _periodic(keys)
    ends = np.zeros((2, keys.joints))
    if end_velocities_rad_s is not None:
        ends = _end_pair(end_velocities_rad_s, keys.joints)
    sub, diag, sup, rhs = _interior_rows(keys)
    diag[0], sup[0], rhs[0] = 1.0, 0.0, ends[0]
    diag[-1], sub[-1], rhs[-1] = 1.0, 0.0, ends[1]
    return hermite_through(keys, solve_tridiagonal(sub, diag, sup, rhs))


def _end_pair(pair: ArrayLike, joints: int) -> FloatArray:
    """``(start, end)`` velocities, each a scalar or one per joint, as shape (2, joints)."""
    try:
        start, end = pair  # type: ignore[misc,str-unpack]
        ends = np.stack([np.broadcast_to(np.asarray(v, dtype=np.float64), (joints,)) for v in (start, end)])
    except (TypeError, ValueError):
        raise KeyframeError(
            f"end_velocities_rad_s must be a pair (start, end), each a scalar or {joints} values; got {pair!r}"
        ) from None
    if not np.all(np.isfinite(ends)):
        raise KeyframeError("end_velocities_rad_s must be finite")
    return ends


def not_a_knot(keys: Keyframes) -> PiecewisePolynomial:
    """Not-a-knot cubic spline: the third derivative is continuous at the second and the
    second-to-last keyframe. Interpolating; C2. Three keyframes give their parabola, two a line.
    """
    if keys.periodic:
        return _periodic(keys)
    if keys.count == 2:
        return _straight(keys)
    if keys.count == 3:
        return hermite_through(keys, _parabola_velocities(keys))
    h, delta = keys.durations_s, keys.chord_velocities
    sub, diag, sup, rhs = _interior_rows(keys)
    span = h[0] + h[1]
    diag[0], sup[0] = h[1], span
    rhs[0] = ((h[0] + 2.0 * span) * h[1] * delta[0] + h[0] ** 2 * delta[1]) / span
    span = h[-1] + h[-2]
    diag[-1], sub[-1] = h[-2], span
    rhs[-1] = (h[-1] ** 2 * delta[-2] + (2.0 * span + h[-1]) * h[-2] * delta[-1]) / span
    return hermite_through(keys, solve_tridiagonal(sub, diag, sup, rhs))
