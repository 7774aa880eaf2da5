"""Continuity, measured from the coefficients at every knot (and a loop's seam).

A family's docstring says what class it should reach; this module says what it does reach.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from motionkit.curve import FloatArray, PiecewisePolynomial

# A jump is real when it exceeds this fraction of the largest value of that derivative at any
# knot (or 1 rad/s**d, whichever is larger): rounding in a 60-knot fit stays far below it.
RELATIVE_TOLERANCE = 1e-9
# ... and what rounding can make in evaluating the segment's polynomial at its end: this
# fraction of the sum of its terms' sizes (a high-degree polynomial that swings far between
# knots, Lagrange's through twelve, rounds by more than the first allowance; 1e-12 is some
# 4,500 times the machine epsilon).
ROUNDING_ALLOWANCE = 1e-12
HIGHEST_CLASS = 2

NDArrayInt = NDArray[np.int_]
NDArrayBool = NDArray[np.bool_]


def _term_sizes(curve: PiecewisePolynomial, derivative: int) -> FloatArray:
    """Per knot, the sum of the sizes of the terms of the derivative's polynomial evaluated at
    the end of the segment before it (what its rounding is relative to), (knots, joints)."""
    coeffs = np.abs(curve.derivative(derivative).coeffs)
    h = np.diff(curve.breakpoints_s)
    sizes = coeffs[-1].copy()
    for k in range(coeffs.shape[0] - 2, -1, -1):
        sizes = sizes * h[:, None] + coeffs[k]
    result: FloatArray = sizes if curve.periodic else sizes[:-1]
    return result


def knot_values(curve: PiecewisePolynomial, derivative: int) -> tuple[FloatArray, FloatArray]:
    """Left and right limits of a derivative at every knot, each (knots, joints).

    Knots are the interior breakpoints, plus the seam (last segment's end against the first
    segment's start) of a periodic curve.
    """
    coeffs = curve.derivative(derivative).coeffs
    h = np.diff(curve.breakpoints_s)
    ends = coeffs[-1].copy()
    for k in range(coeffs.shape[0] - 2, -1, -1):  # Horner at u = h
        ends = ends * h[:, None] + coeffs[k]
    starts = coeffs[0]
    if curve.periodic:
        return ends, np.roll(starts, -1, axis=0)
    return ends[:-1], starts[1:]


def knot_times(curve: PiecewisePolynomial) -> FloatArray:
    """Times of the knots :func:`knot_values` reports (a seam is reported at the period's end)."""
    return curve.breakpoints_s[1:] if curve.periodic else curve.breakpoints_s[1:-1]


@dataclass(frozen=True, eq=False)
class ContinuityReport:
    """Jumps and achieved class at every knot.

    Attributes
    ----------
    knots_s : (knots,)
        Knot times; for a loop the last one is the seam.
    jumps : (knots, 3, joints)
        Absolute jumps in position (rad), velocity (rad/s) and acceleration (rad/s^2).
    tolerances : (3,)
        Jump size below which a derivative counts as continuous at every knot.
    steps : (knots, 3, joints)
        Where a jump is real: beyond the tolerance and beyond what rounding in evaluating the
        segment's polynomial at the knot can make (:data:`ROUNDING_ALLOWANCE`).
    classes : (knots, joints)
        Highest ``d`` with derivatives ``0..d`` continuous, capped at 2; -1 for a position jump.
    geometric : (knots,)
        True where the velocity jumps only in length, not direction, in joint space (G1).
    periodic : bool
    """

    knots_s: FloatArray
    jumps: FloatArray
    tolerances: FloatArray
    steps: NDArrayBool
    classes: NDArrayInt
    geometric: NDArrayBool
    periodic: bool

    @cached_property  # asked once a knot by the reports: computed once
    def knot_classes(self) -> NDArrayInt:
        """Class of each knot over all joints, (knots,)."""
        if self.classes.shape[0] == 0:
            return np.zeros(0, dtype=int)
        result: NDArrayInt = self.classes.min(axis=1)
        return result

    @property
    def overall(self) -> int:
        """Class of the whole curve (2 when it has no knots: one polynomial is smooth)."""
        return int(self.knot_classes.min()) if self.knot_classes.size else HIGHEST_CLASS

    def label(self, knot: int | None = None) -> str:
        """``"C2"``, ``"C1"``, ``"C0"``, ``"G1"`` (C0 with matching tangent direction) or
        ``"discontinuous"``, for one knot or (``None``) the whole curve."""
        if knot is None:
            value = self.overall
            g1 = bool(np.all(self.geometric[self.knot_classes == 0])) and value == 0
        else:
            value = int(self.knot_classes[knot])
            g1 = bool(self.geometric[knot])
        if value < 0:
            return "discontinuous"
        if value == 0 and g1:
            return "G1"
        return f"C{value}"


def continuity_report(curve: PiecewisePolynomial) -> ContinuityReport:
    """Measure position, velocity and acceleration jumps at every knot of ``curve``."""
    lefts, rights = zip(*(knot_values(curve, d) for d in range(3)), strict=True)
    left, right = np.stack(lefts, axis=1), np.stack(rights, axis=1)  # (knots, 3, joints)
    jumps = np.abs(right - left)
    scale = np.maximum(np.abs(left), np.abs(right)).max(axis=(0, 2)) if jumps.shape[0] else np.zeros(3)
    tolerances = RELATIVE_TOLERANCE * np.maximum(scale, 1.0)
    rounding = ROUNDING_ALLOWANCE * np.stack([_term_sizes(curve, d) for d in range(3)], axis=1)
    smooth = (jumps <= tolerances[None, :, None]) | (jumps <= rounding)
    # class = number of leading continuous derivatives - 1
    classes = np.cumprod(smooth, axis=1).sum(axis=1) - 1
    v_left, v_right = left[:, 1], right[:, 1]
    norms = np.linalg.norm(v_left, axis=1) * np.linalg.norm(v_right, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.einsum("kj,kj->k", v_left, v_right) / norms
    geometric = (classes.min(axis=1, initial=HIGHEST_CLASS) == 0) & (norms > 0) & (cosine >= 1 - 1e-9)
    return ContinuityReport(
        knots_s=knot_times(curve),
        jumps=jumps,
        tolerances=tolerances,
        steps=~smooth,
        classes=classes.astype(int),
        geometric=geometric,
        periodic=curve.periodic,
    )
