"""The one representation every interpolation family compiles to.

A :class:`PiecewisePolynomial` is a list of breakpoints in seconds and, per segment and joint,
the coefficients of a polynomial in the *local* time ``u = t - breakpoints_s[i]`` (seconds),
lowest power first::

    q_j(t) = sum_k coeffs[k, i, j] * u**k        for breakpoints_s[i] <= t < breakpoints_s[i+1]

Evaluation, derivatives, time scaling and re-parameterisation are written once, here, against
that form; limits, continuity, streams and plots read it too.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionkit.errors import InputError
from motionkit.numbers import float_array, real

if TYPE_CHECKING:
    from collections.abc import Sequence

FloatArray = NDArray[np.float64]

# Evaluation groups samples by segment and does one matrix product per segment and derivative:
# the lecture's U^T (M B), with the block M B already folded into the coefficients. When samples
# are scattered over many segments, a batched product over per-sample gathered blocks is cheaper
# than a Python loop over segments; this is the average run length below which we switch.
_MIN_RUN_FOR_GROUPING = 48


def _falling_factorials(size: int) -> FloatArray:
    """``F[d, k] = k! / (k - d)!`` for ``k >= d`` (zero otherwise): derivative factors."""
    table = np.zeros((size, size))
    for d in range(size):
        for k in range(d, size):
            table[d, k] = math.perm(k, d)
    return table


def locate(breaks: list[float], periodic: bool, t_s: float) -> tuple[int, float]:
    """The segment of the breakpoints ``breaks`` (a list: one time is cheaper in plain floats)
    that holds ``t_s``, and the time into it: a loop (``periodic``) wraps, an open curve's time is
    clamped to its span. The one lookup of every evaluation at one time."""
    t = float(t_s)
    if not math.isfinite(t):
        raise InputError("t_s must be finite")
    first, last = breaks[0], breaks[-1]
    if periodic:
        t = first + math.fmod(t - first, last - first)
        if t < first:
            t += last - first
    else:
        t = min(max(t, first), last)
    segment = min(max(bisect.bisect_right(breaks, t) - 1, 0), len(breaks) - 2)
    return segment, t - breaks[segment]


@dataclass(frozen=True, eq=False)
class PiecewisePolynomial:
    """Piecewise polynomial in joint space, vectorised over joints.

    Parameters
    ----------
    breakpoints_s : array, shape (segments + 1,)
        Strictly increasing segment boundaries, seconds.
    coeffs : array, shape (order + 1, segments, joints)
        Local power-basis coefficients, lowest power first; ``coeffs[k]`` is in rad / s**k.
    periodic : bool
        If true the curve repeats with period ``breakpoints_s[-1] - breakpoints_s[0]`` and
        evaluation wraps time; the seam is the knot between the last and the first segment.
    """

    breakpoints_s: FloatArray
    coeffs: FloatArray
    periodic: bool = False

    def __post_init__(self) -> None:
        breaks = np.array(self.breakpoints_s, dtype=np.float64)
        coeffs = np.array(self.coeffs, dtype=np.float64)
        if breaks.ndim != 1 or breaks.size < 2:
            raise InputError(f"breakpoints_s must be 1-D with at least 2 entries, got shape {breaks.shape}")
        if coeffs.ndim != 3 or coeffs.shape[1] != breaks.size - 1 or coeffs.shape[0] < 1:
            raise InputError(f"coeffs must have shape (order+1, {breaks.size - 1}, joints), got {coeffs.shape}")
        if not (np.all(np.isfinite(breaks)) and np.all(np.isfinite(coeffs))):
            raise InputError("breakpoints_s and coeffs must be finite")
        if np.any(np.diff(breaks) <= 0):
            bad = int(np.flatnonzero(np.diff(breaks) <= 0)[0])
            raise InputError(
                f"breakpoints_s must be strictly increasing: breakpoint {bad + 1} "
                f"({float(breaks[bad + 1]):g}) is not after breakpoint {bad} ({float(breaks[bad]):g})"
            )
        breaks.setflags(write=False)
        coeffs.setflags(write=False)
        object.__setattr__(self, "breakpoints_s", breaks)
        object.__setattr__(self, "coeffs", coeffs)

    # ----------------------------------------------------------------------------- shape
    @property
    def order(self) -> int:
        """Highest power of the local time (3 for a cubic)."""
        return int(self.coeffs.shape[0]) - 1

    @property
    def segments(self) -> int:
        """Number of polynomial pieces."""
        return int(self.coeffs.shape[1])

    @property
    def joints(self) -> int:
        """Number of joints (the last axis of every evaluation)."""
        return int(self.coeffs.shape[2])

    @property
    def start_s(self) -> float:
        """Time of the first breakpoint, seconds."""
        return float(self.breakpoints_s[0])

    @property
    def end_s(self) -> float:
        """Time of the last breakpoint, seconds."""
        return float(self.breakpoints_s[-1])

    @property
    def duration_s(self) -> float:
        """Length of the span; for a periodic curve, one period."""
        return self.end_s - self.start_s

    @property
    def period_s(self) -> float | None:
        """The period of a periodic curve, seconds (None for an open one)."""
        return self.duration_s if self.periodic else None

    def __repr__(self) -> str:
        kind = "periodic" if self.periodic else "open"
        return (
            f"PiecewisePolynomial(order={self.order}, segments={self.segments}, "
            f"joints={self.joints}, span=[{self.start_s:g}, {self.end_s:g}] s, {kind})"
        )

    @cached_property
    def _block_cache(self) -> dict[int, FloatArray]:
        return {}

    def _blocks(self, derivative: int) -> FloatArray:
        """Coefficients of ``q^(derivative)`` as contiguous per-segment blocks, (segments, K-d, joints)."""
        cache = self._block_cache
        if derivative not in cache:
            size = self.order + 1
            factors = _falling_factorials(size)[derivative, derivative:, None, None]
            block = (self.coeffs[derivative:] * factors).transpose(1, 0, 2)
            cache[derivative] = np.ascontiguousarray(block)
        return cache[derivative]

    # ------------------------------------------------------------------------ evaluation
    def __call__(self, t_s: ArrayLike, derivative: int = 0) -> FloatArray:
        """Positions (or a derivative) at ``t_s``.

        Returns shape ``(len(t_s), joints)``; a scalar time gives shape ``(1, joints)``.
        Units: rad / s**derivative.
        """
        values: FloatArray = self.evaluate(t_s, (derivative,))[0]
        return values

    def evaluate(self, t_s: ArrayLike, derivatives: Sequence[int] = (0, 1, 2)) -> FloatArray:
        """Several derivatives at once, sharing the segment search and the powers of ``u``.

        Returns shape ``(len(derivatives), len(t_s), joints)``.
        """
        orders = [int(d) for d in derivatives]
        if any(d < 0 for d in orders):
            raise InputError(f"derivative orders must be >= 0, got {orders}")
        if isinstance(t_s, float | int | np.floating | np.integer) and not isinstance(t_s, bool):
            return self._evaluate_one(float(t_s), orders)  # a loop's cycle: one time, a tenth of the cost
        segment, u = self._locate(np.atleast_1d(float_array(t_s, "t_s")).ravel())
        size = self.order + 1
        powers = np.empty((size, u.size))  # U: row k holds u**k
        powers[0] = 1.0
        for k in range(1, size):
            powers[k] = powers[k - 1] * u
        out = np.empty((len(orders), u.size, self.joints))
        if u.size == 0:
            return out
        cuts = np.flatnonzero(np.diff(segment)) + 1
        grouped = (cuts.size + 1) * _MIN_RUN_FOR_GROUPING <= u.size
        starts = np.concatenate(([0], cuts)).tolist()
        stops = np.concatenate((cuts, [u.size])).tolist()
        for row, d in enumerate(orders):
            if d >= size:
                out[row] = 0.0  # derivatives beyond the order vanish
                continue
            blocks, basis = self._blocks(d), powers[: size - d]
            if not grouped:  # scattered samples: one batched product over gathered blocks
                out[row] = np.matmul(basis.T[:, None, :], blocks[segment])[:, 0, :]
                continue
            for lo, hi in zip(starts, stops, strict=True):
                np.matmul(basis[:, lo:hi].T, blocks[segment[lo]], out=out[row, lo:hi])
        return out

    @cached_property
    def break_list(self) -> list[float]:
        """The breakpoints as plain floats (one time at a time is cheaper so; not to be changed)."""
        return [float(b) for b in self.breakpoints_s]

    def _evaluate_one(self, t: float, orders: list[int]) -> FloatArray:
        """:meth:`evaluate` at one time: the same segment and the same products, without the
        array machinery (bisect on the breakpoints, one small product per derivative)."""
        if not math.isfinite(t):
            raise InputError("t_s must be finite")
        breaks = self.break_list
        if self.periodic:
            t = breaks[0] + float(np.mod(t - breaks[0], self.duration_s))
        else:
            slack = 1e-9 * max(1.0, abs(breaks[-1]), abs(breaks[0]))
            if t < breaks[0] - slack or t > breaks[-1] + slack:
                raise InputError(f"t_s={t:g} is outside the curve's span [{self.start_s:g}, {self.end_s:g}] s")
        segment = min(max(bisect.bisect_right(breaks, t) - 1, 0), self.segments - 1)
        u = t - breaks[segment]
        size = self.order + 1
        powers = np.empty(size)
        powers[0] = 1.0
        for k in range(1, size):
            powers[k] = powers[k - 1] * u
        out = np.empty((len(orders), 1, self.joints))
        for row, d in enumerate(orders):
            if d >= size:
                out[row] = 0.0
                continue
            np.matmul(powers[: size - d], self._blocks(d)[segment], out=out[row, 0])
        return out

    @cached_property
    def state_table(self) -> FloatArray:
        """Per segment, the block that takes the powers of ``u`` to p, v and a of every joint at
        once: (segments, order + 1, 3 * joints)."""
        size = self.order + 1
        table = np.zeros((self.segments, size, 3, self.joints))
        for d in range(min(3, size)):
            table[:, : size - d, d, :] = self._blocks(d)
        return np.ascontiguousarray(table.reshape(self.segments, size, 3 * self.joints))

    def state_at(self, t_s: float) -> FloatArray:
        """(3, joints): position, velocity and acceleration at one time, in one product (a
        loop's cycle: the cheapest way to the state). A loop wraps; an open curve's time is
        clamped to its span (its end's velocity and acceleration there, as they are)."""
        segment, u = self.locate_one(t_s)
        size = self.order + 1
        powers = [1.0] * size
        for k in range(1, size):
            powers[k] = powers[k - 1] * u
        result: FloatArray = (np.array(powers) @ self.state_table[segment]).reshape(3, self.joints)
        return result

    def locate_one(self, t_s: float) -> tuple[int, float]:
        """The segment and the time into it at one time, as :meth:`state_at` takes it: a loop
        wraps, an open curve's time is clamped to its span."""
        return locate(self.break_list, self.periodic, t_s)

    def _locate(self, t: FloatArray) -> tuple[NDArray[np.intp], FloatArray]:
        """Segment index and local time for each time; wraps periodic curves."""
        if not np.all(np.isfinite(t)):
            raise InputError("t_s must be finite")
        breaks = self.breakpoints_s
        if self.periodic:
            t = breaks[0] + np.mod(t - breaks[0], self.duration_s)
        else:
            slack = 1e-9 * max(1.0, abs(self.end_s), abs(self.start_s))
            outside = (t < breaks[0] - slack) | (t > breaks[-1] + slack)
            if np.any(outside):
                bad = float(t[np.flatnonzero(outside)[0]])
                raise InputError(f"t_s={bad:g} is outside the curve's span [{self.start_s:g}, {self.end_s:g}] s")
        segment = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, self.segments - 1)
        return segment, t - breaks[segment]

    # ------------------------------------------------------------------------- new curves
    def derivative(self, order: int = 1) -> PiecewisePolynomial:
        """The ``order``-th derivative as a new curve (same breakpoints)."""
        if order < 0:
            raise InputError(f"order must be >= 0, got {order}")
        coeffs = self.coeffs
        for _ in range(order):
            if coeffs.shape[0] == 1:
                coeffs = np.zeros_like(coeffs)
                continue
            powers = np.arange(1, coeffs.shape[0], dtype=np.float64)
            coeffs = coeffs[1:] * powers[:, None, None]
        return PiecewisePolynomial(self.breakpoints_s, coeffs, self.periodic)

    def time_scaled(self, factor: float) -> PiecewisePolynomial:
        """The same path, ``factor`` times slower: ``q_new(t) = q(t / factor)``.

        Velocities scale by ``1/factor``, accelerations by ``1/factor**2``, jerk by
        ``1/factor**3``. Breakpoints (and so the start time) are multiplied by ``factor``.
        """
        factor = real(factor, "time scale factor")
        if not (math.isfinite(factor) and factor > 0):
            raise InputError(f"time scale factor must be finite and > 0, got {factor!r}")
        with np.errstate(over="ignore", under="ignore"):
            scale = factor ** -np.arange(self.order + 1, dtype=np.float64)
            coeffs = self.coeffs * scale[:, None, None]
            breaks = self.breakpoints_s * factor
        lost = (coeffs == 0) & (self.coeffs != 0)  # a coefficient rounded away to nothing
        if (
            not (np.all(np.isfinite(coeffs)) and np.all(np.isfinite(breaks)))
            or lost.any()
            or np.any(np.diff(breaks) <= 0)
        ):
            raise InputError(f"time scale factor {factor:g} takes this curve beyond what floats hold")
        return PiecewisePolynomial(breaks, coeffs, self.periodic)

    def refined(self, times_s: ArrayLike) -> PiecewisePolynomial:
        """The same curve with a breakpoint added at each of ``times_s`` inside its span, each
        new piece the old one re-expanded about its new start (its Taylor coefficients there)."""
        t = np.atleast_1d(float_array(times_s, "times_s")).ravel()
        breaks = np.union1d(self.breakpoints_s, t[(t > self.start_s) & (t < self.end_s)])
        if breaks.size == self.breakpoints_s.size:
            return self
        taylor = self.evaluate(breaks[:-1], range(self.order + 1))  # q^(k) at each new start
        factorials = np.cumprod(np.concatenate(([1.0], np.arange(1.0, self.order + 1))))
        return PiecewisePolynomial(breaks, taylor / factorials[:, None, None], self.periodic)

    def coefficients_on(self, breaks_s: ArrayLike) -> FloatArray:
        """The curve's coefficients on another grid, shape (order + 1, len(breaks_s) - 1, joints).

        ``breaks_s`` is increasing, inside the span (a loop's may run over several periods) and
        holds the curve's own breakpoints there, so each new piece lies in one segment: the one
        under its middle (never a neighbour a rounded breakpoint would pick), re-expanded about
        the piece's start.
        """
        b = np.asarray(float_array(breaks_s, "breaks_s"), dtype=np.float64)
        starts, mids = b[:-1], 0.5 * (b[:-1] + b[1:])
        segment, u = self._locate(mids)
        d = u - (mids - starts)  # the piece's start in its segment's local time
        c = self.coeffs[:, segment, :]
        out = np.zeros_like(c)
        for i in range(c.shape[0]):  # c_i (d + w)^i, expanded in w
            for k in range(i + 1):
                out[k] += c[i] * (math.comb(i, k) * d ** (i - k))[:, None]
        return out

    def reversed(self) -> PiecewisePolynomial:
        """The curve played backwards on the same span: ``q_new(t) = q(start + end - t)``.

        Positions and accelerations are the same at mirrored times; velocities change sign.
        """
        c = self.coeffs
        h = np.diff(self.breakpoints_s)[:, None]
        # each piece about its far end: q(h - w) = sum_i c_i (h - w)^i, expanded in w
        flipped = np.zeros_like(c)
        for i in range(c.shape[0]):
            for k in range(i + 1):
                flipped[k] += c[i] * (math.comb(i, k) * (-1.0) ** k) * h ** (i - k)
        breaks = self.start_s + self.end_s - self.breakpoints_s[::-1]
        breaks[[0, -1]] = self.start_s, self.end_s  # the same span, to the last bit
        return PiecewisePolynomial(breaks, flipped[:, ::-1], self.periodic)

    def unrolled(self, loops: int) -> PiecewisePolynomial:
        """``loops`` periods of a periodic curve as one open curve."""
        if not self.periodic:
            raise InputError("only a periodic curve can be unrolled")
        if loops < 1:
            raise InputError(f"loops must be >= 1, got {loops}")
        inner = self.breakpoints_s[:-1] - self.start_s
        laps = np.arange(loops)[:, None] * self.duration_s
        breaks = np.concatenate([(inner + laps).ravel(), [loops * self.duration_s]]) + self.start_s
        return PiecewisePolynomial(breaks, np.tile(self.coeffs, (1, loops, 1)))


def join(curves: Sequence[PiecewisePolynomial]) -> PiecewisePolynomial:
    """One open curve: each curve shifted in time to start where the one before ends.

    The first keeps its start time; orders are padded to the highest. The joints must match.
    """
    if not curves:
        raise InputError("nothing to join")
    if len({c.joints for c in curves}) != 1:
        raise InputError(f"curves to join have different joint counts: {[c.joints for c in curves]}")
    size = max(c.order for c in curves) + 1
    breaks, blocks = [np.array([curves[0].start_s])], []
    for curve in curves:
        shift = breaks[-1][-1] - curve.start_s
        breaks.append(curve.breakpoints_s[1:] + shift)
        padded = np.zeros((size, curve.segments, curve.joints))
        padded[: curve.order + 1] = curve.coeffs
        blocks.append(padded)
    return PiecewisePolynomial(np.concatenate(breaks), np.concatenate(blocks, axis=1))


@dataclass(frozen=True, eq=False)
class JointCurve:
    """A curve whose columns are named joints: what may reach a robot (DESIGN.md, invariant 9).

    Parameters
    ----------
    curve : PiecewisePolynomial
        The motion of the named joints, radians and seconds.
    joints : tuple of str, shape (curve.joints,)
        The joint each column drives, in column order; each named once.
    """

    curve: PiecewisePolynomial
    joints: tuple[str, ...]

    def __post_init__(self) -> None:
        names = tuple(self.joints)
        if len(names) != self.curve.joints:
            raise InputError(
                f"{self.curve.joints} joint names for a curve of {self.curve.joints} joints, got {len(names)}"
            )
        twice = next((n for k, n in enumerate(names) if n in names[:k]), None)
        if twice is not None:
            raise InputError(f"joint {twice!r} is named twice")
        object.__setattr__(self, "joints", names)

    def on(self, names: Sequence[str], hold_rad: ArrayLike) -> PiecewisePolynomial:
        """The curve over the joints ``names`` (a robot's, in its order): each named column
        where its joint stands, every other joint constant at its entry of ``hold_rad`` (len(names),)."""
        order = list(names)
        hold = np.asarray(hold_rad, dtype=np.float64)
        if hold.shape != (len(order),):
            raise InputError(f"hold_rad needs {len(order)} angles, one per joint; got shape {hold.shape}")
        unknown = next((n for n in self.joints if n not in order), None)
        if unknown is not None:
            raise InputError(f"joint {unknown!r} is not one of {', '.join(order)}")
        columns = [order.index(n) for n in self.joints]
        coeffs = np.zeros((self.curve.order + 1, self.curve.segments, len(order)))
        coeffs[0] = hold
        coeffs[:, :, columns] = self.curve.coeffs
        return PiecewisePolynomial(self.curve.breakpoints_s, coeffs, self.curve.periodic)
