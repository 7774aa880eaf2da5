"""A curve's path at constant joint-space speed: re-parameterisation by arc length (the
lecture's curve "parameterised by arcs"). Returns a new curve with the same interface."""

from __future__ import annotations

import math

import numpy as np

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import KeyframeError
from motionkit.families.keyframes import Keyframes
from motionkit.families.quintic import quintic_segments
from motionkit.limits import LIMIT_RANGES
from motionkit.numbers import real

_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)


# Knots are added until the path turns by at most this much between neighbours.
_MAX_TURN_PER_PIECE_RAD = math.radians(2.0)
_PROBES_PER_SEGMENT = 64
_MAX_REFINEMENTS = 12
_MAX_KNOTS_PER_SEGMENT = 1000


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


def _arc_curve(curve: PiecewisePolynomial, grid: FloatArray, speed: float) -> tuple[PiecewisePolynomial, FloatArray]:
    """Quintic Hermite through ``curve`` at ``grid`` timed by arc length; and the grid times kept."""
    b = curve.breakpoints_s
    piece = np.diff(grid)
    mids = (grid[:-1, None] + piece[:, None] * (_GAUSS_NODES + 1) / 2).ravel()
    rates = np.linalg.norm(curve(mids, 1), axis=1).reshape(piece.size, -1)
    arc = np.concatenate([[0.0], np.cumsum(rates @ _GAUSS_WEIGHTS * piece / 2)])
    moving = np.diff(arc) > 1e-12 * max(float(arc[-1]), 1e-300)
    if not moving.any():
        raise KeyframeError("the path has zero length: nothing to traverse")
    p, v, a = curve.evaluate(grid, (0, 1, 2))
    norm = np.linalg.norm(v, axis=1)
    fast = norm > 1e-9 * max(float(norm.max()), 1e-300)
    tangent = np.zeros_like(v)
    tangent[fast] = v[fast] / norm[fast, None]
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
    curvature = np.zeros_like(v)
    along = np.einsum("nj,nj->n", a, tangent)
    curvature[fast] = (a[fast] - along[fast, None] * tangent[fast]) / norm[fast, None] ** 2
    keep = np.concatenate([[True], moving])  # drop knots that add no length
    keys = Keyframes(arc[keep] / speed + b[0], p[keep], curve.periodic)
    return quintic_segments(keys, tangent[keep] * speed, curvature[keep] * speed**2), grid[keep]


def _speed_errors(curve: PiecewisePolynomial, speed: float) -> FloatArray:
    """Largest relative speed error inside each segment, (segments,)."""
    b = curve.breakpoints_s
    t = b[:-1, None] + np.diff(b)[:, None] * np.linspace(0.0625, 0.9375, 8)
    speeds = np.linalg.norm(curve(t.ravel(), 1), axis=1).reshape(t.shape)
    result: FloatArray = np.abs(speeds / speed - 1.0).max(axis=1)
    return result


def by_arc_length(
    curve: PiecewisePolynomial, speed_rad_s: float, knots_per_segment: int = 16, tolerance: float = 1e-3
) -> PiecewisePolynomial:
    """The same joint-space path traversed at constant speed ``speed_rad_s`` (Euclidean norm
    of the joint velocity vector): the lecture's curve "parameterised by arcs".

    Each segment is cut into at least ``knots_per_segment`` pieces, and into more where the
    path turns (at most 2 degrees per piece); arc length comes from 8-point Gauss-Legendre
    quadrature on each piece; the new curve is a quintic Hermite through the same points at
    times ``arc length / speed``, with the unit tangent times speed as velocity and the
    curvature vector times speed squared as acceleration. It is C2. Pieces whose speed strays
    more than ``tolerance`` (relative) from ``speed_rad_s`` are halved until none does. A path
    that stops and turns back on itself has no constant-speed form: that is refused.
    """
    speed = real(speed_rad_s, "speed_rad_s", KeyframeError)
    low, high = LIMIT_RANGES["max_velocity_rad_s"]  # a speed some joint limit could allow
    if not low <= speed <= high:
        raise KeyframeError(f"speed_rad_s is {speed:g}; allowed {low:g}..{high:g}")
    if not (isinstance(knots_per_segment, int) and 1 <= knots_per_segment <= _MAX_KNOTS_PER_SEGMENT):
        raise KeyframeError(
            f"knots_per_segment must be a whole number 1..{_MAX_KNOTS_PER_SEGMENT}, got {knots_per_segment!r}"
        )
    tolerance = real(tolerance, "tolerance", KeyframeError)
    if not 1e-9 <= tolerance <= 0.5:
        raise KeyframeError(f"tolerance is {tolerance:g}; allowed 1e-09..0.5 (relative)")
    grid = _arc_grid(curve, knots_per_segment)
    for _ in range(_MAX_REFINEMENTS):
        arc, kept = _arc_curve(curve, grid, speed)
        errors = _speed_errors(arc, speed)
        bad = errors > tolerance
        if not bad.any():
            return arc
        grid = np.sort(np.concatenate([grid, (kept[:-1][bad] + kept[1:][bad]) / 2]))
    worst = int(np.argmax(errors))
    raise KeyframeError(
        f"could not hold the speed within {tolerance:g} near t={kept[worst]:.4g} s (off by "
        f"{errors[worst]:.2g}): the path nearly stops and turns sharply there"
    )
