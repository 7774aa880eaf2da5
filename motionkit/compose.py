"""Composition: motions combined as algebra on the one curve form.

Every function here takes motions with named joints (a :class:`~motionkit.curve.JointCurve`, or
a loaded motion file) and returns a ``JointCurve`` whose curve is an exact
:class:`~motionkit.curve.PiecewisePolynomial`: sums and products of polynomials on the union of
the inputs' breakpoints, never samples. So :func:`motionkit.limits.check_limits` proves a
composed animation exactly, as it proves a keyframed one, and :func:`check_layers` says which
layer of a composition breaks a limit first.

Radians and seconds. Outside its own span an open curve holds its end poses (at rest), so a
layer that ends leaves its last offset, and a crossfade's outgoing motion is held under the
fade. A looping motion (``periodic``) takes part as one period where a composition is open;
:meth:`PiecewisePolynomial.unrolled` makes it several.

- :func:`reverse`, :func:`time_scale`, :func:`warp` (a timing curve: slow in, a pause, double
  speed), :func:`slice`, :func:`concat`: time.
- :func:`blend` (a fixed mix), :func:`crossfade` (eased over an overlap: C2 at both seams when
  the ease is C2 and the motions are).
- :func:`add` (an additive layer: a nod on top of a walk; :func:`delta` makes a posed motion an
  offset) and :func:`override` (a layer that takes joints over, faded in and out).
- :func:`oscillator` (a sine within a stated error bound) and :func:`noise` (a seeded C2 loop):
  procedural layers that loop seamlessly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from motionkit.curve import FloatArray, JointCurve, PiecewisePolynomial, join
from motionkit.eases import EASES, shape
from motionkit.errors import InputError
from motionkit.families import interpolate
from motionkit.families.keyframes import Keyframes
from motionkit.families.quintic import quintic_segments
from motionkit.limits import JointLimits, LimitReport, check_limits, position_range
from motionkit.numbers import real

_SAME_S = 1e-9  # breakpoints closer than this (s, relative to the span) are one
_SEAM_RAD = 1e-9  # concat: a seam that moves more than this is a jump
OSCILLATOR_TOLERANCE_RAD = 1e-6


# ----------------------------------------------------------------------------- the pieces
def as_joint_curve(motion: Any) -> JointCurve:
    """A ``JointCurve``, or a loaded motion (``.curve()`` and ``.joints``) as one."""
    if isinstance(motion, JointCurve):
        return motion
    if hasattr(motion, "curve") and hasattr(motion, "joints"):
        return JointCurve(motion.curve(), tuple(motion.joints))
    if isinstance(motion, PiecewisePolynomial):
        raise InputError("a composition needs joint names: give JointCurve(curve, joints)")
    raise InputError(f"not a motion: {type(motion).__name__}")


def _open(curve: PiecewisePolynomial) -> PiecewisePolynomial:
    """A loop as one open period."""
    return PiecewisePolynomial(curve.breakpoints_s, curve.coeffs) if curve.periodic else curve


def _breaks_within(curve: PiecewisePolynomial, lo: float, hi: float) -> FloatArray:
    """The curve's breakpoints in [lo, hi]; a loop's repeated over every period there."""
    if not curve.periodic:
        b = curve.breakpoints_s
        return b[(b >= lo) & (b <= hi)]
    inner = curve.breakpoints_s[:-1] - curve.start_s
    first = math.floor((lo - curve.start_s) / curve.duration_s)
    last = math.ceil((hi - curve.start_s) / curve.duration_s)
    laps = curve.start_s + curve.duration_s * np.arange(first, last + 1)
    every = (laps[:, None] + inner[None, :]).ravel()
    return every[(every >= lo) & (every <= hi)]


def _union(lo: float, hi: float, *curves: PiecewisePolynomial) -> FloatArray:
    """Breakpoints on [lo, hi]: its ends and every curve's inside, near twins merged."""
    every = np.unique(np.concatenate([[lo, hi], *(_breaks_within(c, lo, hi) for c in curves)]))
    keep = np.concatenate(([True], np.diff(every) > _SAME_S * max(1.0, hi - lo)))
    out: FloatArray = every[keep]
    out[-1] = hi
    return out


def _on(curve: PiecewisePolynomial, breaks: FloatArray, size: int) -> FloatArray:
    """The curve's coefficients on ``breaks`` (which hold its own breakpoints there), ``size``
    terms, shape (size, len(breaks) - 1, joints); an open curve is held at its end poses outside
    its span."""
    starts, ends = breaks[:-1], breaks[1:]
    out = np.zeros((size, starts.size, curve.joints))
    if curve.periodic:
        inside = np.ones(starts.size, dtype=bool)
    else:
        mids = 0.5 * (starts + ends)
        inside = (mids > curve.start_s) & (mids < curve.end_s)
        out[0, mids <= curve.start_s] = curve(curve.start_s)[0]
        out[0, mids >= curve.end_s] = curve(curve.end_s)[0]
    if inside.any():
        runs = np.flatnonzero(inside)
        grid = np.concatenate((starts[runs], [ends[runs[-1]]]))
        terms = min(size, curve.order + 1)
        out[:terms, inside] = curve.coefficients_on(grid)[:terms]
    return out


def _times(a: FloatArray, b: FloatArray) -> FloatArray:
    """Per segment and joint, the product of two polynomials (coefficients lowest first)."""
    out = np.zeros((a.shape[0] + b.shape[0] - 1, *np.broadcast_shapes(a.shape[1:], b.shape[1:])))
    for i in range(a.shape[0]):
        out[i : i + b.shape[0]] += a[i] * b
    return out


def _plus(a: FloatArray, b: FloatArray) -> FloatArray:
    """The sum of two coefficient arrays of any orders."""
    out = np.zeros((max(a.shape[0], b.shape[0]), *np.broadcast_shapes(a.shape[1:], b.shape[1:])))
    out[: a.shape[0]] += a
    out[: b.shape[0]] += b
    return out


def _trimmed(coeffs: FloatArray) -> FloatArray:
    """Trailing powers that are zero everywhere dropped (a product's order kept honest)."""
    nonzero = np.flatnonzero(np.any(coeffs != 0, axis=(1, 2)))
    return coeffs[: (int(nonzero[-1]) + 1 if nonzero.size else 1)]


def _ease(ease: str, start_s: float, length_s: float) -> PiecewisePolynomial:
    """The ease from 0 to 1 over [start_s, start_s + length_s], one joint, held outside."""
    if ease not in EASES:
        raise InputError(f"unknown ease {ease!r}; choose one of {', '.join(EASES)}")
    s = shape(ease).time_scaled(length_s)
    return PiecewisePolynomial(s.breakpoints_s + start_s, s.coeffs)


def _seconds(value: float, name: str, positive: bool = False) -> float:
    number = real(value, name)
    if not math.isfinite(number) or number < 0 or (positive and number == 0):
        raise InputError(f"{name} must be a finite number of seconds {'> 0' if positive else '>= 0'}, got {value!r}")
    return number


def _weight(value: float, name: str = "weight") -> float:
    number = real(value, name)
    if not math.isfinite(number):
        raise InputError(f"{name} must be finite, got {value!r}")
    return number


def _columns(base: JointCurve, joints: Sequence[str], what: str) -> list[int]:
    """The base's column of each of ``joints``; a joint the base does not drive is refused."""
    missing = [name for name in joints if name not in base.joints]
    if missing:
        raise InputError(
            f"{what} drives {', '.join(repr(m) for m in missing)}, which the base motion does not "
            f"(it drives {', '.join(base.joints)})"
        )
    return [base.joints.index(name) for name in joints]


def _masked(layer: JointCurve, mask: Sequence[str] | None) -> tuple[str, ...]:
    """The layer's joints that the mask keeps (all without one)."""
    if mask is None:
        return layer.joints
    names = tuple(str(m) for m in mask)
    unknown = [m for m in names if m not in layer.joints]
    if unknown:
        raise InputError(f"mask names {', '.join(repr(u) for u in unknown)}, which the layer does not drive")
    return tuple(n for n in layer.joints if n in names)


def _shifted(curve: PiecewisePolynomial, offset_s: float) -> PiecewisePolynomial:
    return PiecewisePolynomial(curve.breakpoints_s + offset_s, curve.coeffs, curve.periodic)


def _loops(base: PiecewisePolynomial, layers: Sequence[PiecewisePolynomial]) -> bool:
    """Whether the result loops: a looping base stays a loop when every layer loops with a
    period that divides the base's; a one-shot layer on a loop is refused (unroll the base)."""
    if not base.periodic:
        return False
    for layer in layers:
        if not layer.periodic:
            raise InputError(
                "a one-shot layer on a looping base: unroll the base first (curve.unrolled(loops)), so "
                "the layer has a span to play in"
            )
        ratio = base.duration_s / layer.duration_s
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
            raise InputError(
                f"a looping layer of period {layer.duration_s:g} s on a looping base of {base.duration_s:g} s: "
                "the base's period must be a whole number of the layer's"
            )
    return True


# -------------------------------------------------------------------------------- time
def reverse(motion: Any) -> JointCurve:
    """The motion played backwards (velocities change sign)."""
    m = as_joint_curve(motion)
    return JointCurve(m.curve.reversed(), m.joints)


def time_scale(motion: Any, factor: float) -> JointCurve:
    """The motion ``factor`` times slower (``factor`` < 1: faster)."""
    m = as_joint_curve(motion)
    return JointCurve(m.curve.time_scaled(factor), m.joints)


def slice(motion: Any, t0_s: float, t1_s: float) -> JointCurve:
    """The motion between ``t0_s`` and ``t1_s`` (a loop's may wrap), as a clip starting at 0."""
    m = as_joint_curve(motion)
    curve = m.curve
    t0, t1 = real(t0_s, "t0_s"), real(t1_s, "t1_s")
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0):
        raise InputError(f"slice needs t0_s < t1_s, both finite, got {t0_s!r} and {t1_s!r}")
    if not curve.periodic and (t0 < curve.start_s - _SAME_S or t1 > curve.end_s + _SAME_S):
        raise InputError(
            f"slice [{t0:g}, {t1:g}] s is outside the motion's span [{curve.start_s:g}, {curve.end_s:g}] s"
        )
    breaks = _union(t0, t1, curve)
    coeffs = _on(curve, breaks, curve.order + 1)
    return JointCurve(PiecewisePolynomial(breaks - t0, coeffs), m.joints)


def starting_at(motion: Any, start_s: float) -> JointCurve:
    """The motion from ``start_s`` on, as a motion of its own starting at 0: the rest of an
    open one, or a loop turned to begin there (still a loop, seam and all)."""
    m = as_joint_curve(motion)
    curve = m.curve
    start = real(start_s, "start_s")
    if not math.isfinite(start):
        raise InputError(f"start_s must be finite, got {start_s!r}")
    if start == 0.0 and curve.start_s == 0.0:
        return m
    if not curve.periodic:
        if not curve.start_s <= start < curve.end_s:
            raise InputError(f"start_s {start:g} is outside the motion's span [{curve.start_s:g}, {curve.end_s:g}) s")
        return slice(m, start, curve.end_s)
    clip = slice(m, start, start + curve.duration_s).curve
    return JointCurve(PiecewisePolynomial(clip.breakpoints_s, clip.coeffs, periodic=True), m.joints)


def speed_timing(
    speeds: Sequence[tuple[float, float]], ramp_s: float = 0.25, reach_s: float = 0.0
) -> PiecewisePolynomial:
    """A timing curve ``tau(t)`` (one column, from ``tau(0) = 0``): the motion's own time as
    playing time goes on, from speed keys ``(at_s, speed)`` in playing time. Before the first
    key the speed is 1; at each key it goes to the key's speed over ``ramp_s`` (two parabolas,
    so the speed is C1 and ``tau`` C2: piecewise cubic). Speed 0 is a pause, 2 double speed; a
    speed is never negative (play backwards with :func:`reverse`) and the last is not 0. The
    curve's last piece, at the last speed, runs a second past where ``tau`` reaches ``reach_s``."""
    ramp = _seconds(ramp_s, "ramp_s", positive=True)
    if not all(isinstance(k, Sequence) and not isinstance(k, str) and len(k) == 2 for k in speeds):
        raise InputError(f"speed keys are (at_s, speed) pairs, got {speeds!r}")
    keys = [(real(at, "a speed key's time"), real(v, "a speed")) for at, v in speeds]
    if not keys:
        raise InputError("a timing needs at least one speed key (at_s, speed)")
    for k, (at, v) in enumerate(keys):
        if not (math.isfinite(at) and at >= 0 and math.isfinite(v) and v >= 0):
            raise InputError(f"speed key {k + 1} ({at:g} s, speed {v:g}): times and speeds are finite and >= 0")
        if k and at < keys[k - 1][0] + ramp - _SAME_S:
            raise InputError(
                f"speed key {k + 1} at {at:g} s comes before key {k}'s ramp ({keys[k - 1][0]:g} s + {ramp:g} s) ends"
            )
    if keys[-1][1] == 0:
        raise InputError("the last speed is 0: the motion would never end")
    breaks, pieces = [0.0], []  # pieces: (speed at start, acceleration at start, jerk) of each
    speed = 1.0
    for at, target in keys:
        if at > breaks[-1] + _SAME_S:
            breaks.append(at)
            pieces.append((speed, 0.0, 0.0))
        change = target - speed
        jerk = 4.0 * change / ramp**2
        breaks += [at + ramp / 2, at + ramp]
        pieces += [(speed, 0.0, jerk), (speed + change / 2, 2.0 * change / ramp, -jerk)]
        speed = target
    pieces.append((speed, 0.0, 0.0))
    coeffs = np.zeros((4, len(pieces), 1))
    tau, reach = 0.0, _seconds(reach_s, "reach_s")
    for i, (v, a, j) in enumerate(pieces):
        if i == len(pieces) - 1:
            breaks.append(breaks[-1] + max(0.0, reach - tau) / v + 1.0)
        h = breaks[i + 1] - breaks[i]
        coeffs[:, i, 0] = tau, v, a / 2, j / 6
        tau += v * h + a * h**2 / 2 + j * h**3 / 6
    return PiecewisePolynomial(np.array(breaks), coeffs)


def _time_of(timing: PiecewisePolynomial, values: FloatArray, tau: float) -> float:
    """Where the non-decreasing ``timing`` first reaches ``tau`` (``values``: it at its breakpoints)."""
    i = int(np.clip(np.searchsorted(values, tau, side="left") - 1, 0, timing.segments - 1))
    h = timing.breakpoints_s[i + 1] - timing.breakpoints_s[i]
    c = timing.coeffs[:, i, 0].copy()
    c[0] -= tau
    lo, hi = 0.0, h  # bisection on a monotone cubic: 60 halvings reach the last bit of h
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if np.polynomial.polynomial.polyval(mid, c) < 0:
            lo = mid
        else:
            hi = mid
    return float(timing.breakpoints_s[i] + 0.5 * (lo + hi))


def warp(motion: Any, timing: Sequence[tuple[float, float]] | PiecewisePolynomial, ramp_s: float = 0.25) -> JointCurve:
    """The motion played on a timing curve: ``q(start + tau(t))``, from ``t = 0`` until ``tau``
    reaches the motion's end. ``timing`` is speed keys for :func:`speed_timing` (slow in, a
    pause, double speed) or a one-column curve ``tau(t)`` of its own that never decreases and
    starts at 0. The result is exact: each piece the motion's polynomial of ``tau``'s, so a C2
    motion on a C2 timing stays C2 (a cubic timing on a quintic motion: degree 15)."""
    m = as_joint_curve(motion)
    curve = _open(m.curve)
    length = curve.duration_s
    tau = timing if isinstance(timing, PiecewisePolynomial) else speed_timing(timing, ramp_s, length)
    if tau.joints != 1 or tau.periodic:
        raise InputError("a timing curve has one column and does not loop")
    values = tau(tau.breakpoints_s)[:, 0]
    slowest = float(np.min(_position_min(tau.derivative())))
    if abs(values[0]) > _SAME_S or slowest < -1e-9:
        raise InputError("a timing curve starts at 0 and never decreases (tau(start) = 0, tau' >= 0)")
    if values[-1] < length - _SAME_S * max(1.0, length):
        raise InputError(
            f"the timing reaches {values[-1]:g} s of the motion by its end, short of the motion's {length:g} s"
        )
    end = _time_of(tau, values, length) if values[-1] > length else tau.end_s
    inside = (curve.breakpoints_s[1:-1] - curve.start_s).tolist()
    times = [_time_of(tau, values, b) for b in inside]
    lo = tau.start_s
    knots = PiecewisePolynomial(np.array([lo, *times, end]), np.zeros((1, len(times) + 1, 1)))
    grid = _union(lo, end, tau, knots)  # tau's pieces, cut where tau crosses the motion's knots
    t_coeffs = tau.coefficients_on(grid)[:, :, 0]  # tau on each piece: (4, pieces)
    mids = tau(0.5 * (grid[:-1] + grid[1:]))[:, 0] + curve.start_s
    segment = np.clip(np.searchsorted(curve.breakpoints_s, mids, side="right") - 1, 0, curve.segments - 1)
    u = t_coeffs.copy()
    u[0] -= curve.breakpoints_s[segment] - curve.start_s  # tau - the segment's start: its local time
    q = curve.coeffs[:, segment, :]  # (order + 1, pieces, joints)
    result = q[-1:]
    for k in range(q.shape[0] - 2, -1, -1):  # Horner: result * u + q_k
        result = _plus(_times(result, u[:, :, None]), q[k : k + 1])
    return JointCurve(PiecewisePolynomial(grid - lo, _trimmed(result)), m.joints)


def _position_min(curve: PiecewisePolynomial) -> FloatArray:
    return position_range(curve)[0]


def concat(*motions: Any) -> JointCurve:
    """The motions one after another, each starting where the one before ends; a seam where the
    pose jumps is refused (crossfade those instead)."""
    if not motions:
        raise InputError("nothing to concatenate")
    parts = [as_joint_curve(m) for m in motions]
    names = parts[0].joints
    for k, part in enumerate(parts[1:], start=1):
        if set(part.joints) != set(names):
            raise InputError(f"motion {k + 1} drives {', '.join(part.joints)}, the first {', '.join(names)}")
    curves = [_open(p.curve) for p in parts]
    ordered = [c if p.joints == names else _columns_of(c, p.joints, names) for c, p in zip(curves, parts, strict=True)]
    for k in range(1, len(ordered)):
        jump = np.abs(ordered[k](ordered[k].start_s)[0] - ordered[k - 1](ordered[k - 1].end_s)[0])
        if jump.max() > _SEAM_RAD:
            j = int(np.argmax(jump))
            raise InputError(
                f"motion {k + 1} starts {math.degrees(float(jump[j])):.4g} deg from where motion {k} ends "
                f"(joint {names[j]}): crossfade them instead"
            )
    return JointCurve(join(ordered), names)


def _columns_of(curve: PiecewisePolynomial, joints: Sequence[str], order: Sequence[str]) -> PiecewisePolynomial:
    index = [list(joints).index(n) for n in order]
    return PiecewisePolynomial(curve.breakpoints_s, curve.coeffs[:, :, index], curve.periodic)


# ------------------------------------------------------------------------------- mixing
def _aligned(a: JointCurve, b: JointCurve) -> PiecewisePolynomial:
    """``b``'s curve with its columns in ``a``'s order; the two must drive the same joints."""
    if set(a.joints) != set(b.joints):
        raise InputError(f"the motions drive different joints: {', '.join(a.joints)} and {', '.join(b.joints)}")
    return b.curve if a.joints == b.joints else _columns_of(b.curve, b.joints, a.joints)


def blend(a: Any, b: Any, weight: float) -> JointCurve:
    """``(1 - weight) a + weight b``, joint by joint, over both spans (each held past its end).
    Two loops of one period blend into a loop."""
    first, second = as_joint_curve(a), as_joint_curve(b)
    w = _weight(weight)
    ca, cb = first.curve, _aligned(first, second)
    loop = ca.periodic and cb.periodic and abs(ca.duration_s - cb.duration_s) <= _SAME_S * max(1.0, ca.duration_s)
    if not loop:
        ca, cb = _open(ca), _open(cb)
    lo, hi = min(ca.start_s, cb.start_s), max(ca.end_s, cb.end_s)
    breaks = _union(lo, hi, ca, cb)
    size = max(ca.order, cb.order) + 1
    coeffs = (1.0 - w) * _on(ca, breaks, size) + w * _on(cb, breaks, size)
    return JointCurve(PiecewisePolynomial(breaks, coeffs, loop), first.joints)


def crossfade(a: Any, b: Any, overlap_s: float, ease: str = "minjerk") -> JointCurve:
    """``a``, then ``b`` starting ``overlap_s`` before ``a`` ends, mixed over the overlap by the
    ease (one of the live robot's: minjerk, linear, ease-in-out, cartoon). With a C2 ease
    (minjerk, linear, ease-in-out) and C2 motions the result is C2 at both seams: the ease's
    first two derivatives vanish where it starts and ends."""
    first, second = as_joint_curve(a), as_joint_curve(b)
    ca, cb = _open(first.curve), _open(_aligned(first, second))
    overlap = _seconds(overlap_s, "overlap_s", positive=True)
    if overlap > min(ca.duration_s, cb.duration_s) + _SAME_S:
        raise InputError(
            f"overlap_s {overlap:g} is longer than a motion it joins ({ca.duration_s:g} s and {cb.duration_s:g} s)"
        )
    start = ca.end_s - overlap
    cb = _shifted(cb, start - cb.start_s)
    w = _ease(ease, start, overlap)
    breaks = _union(ca.start_s, cb.end_s, ca, cb, w)
    size = max(ca.order, cb.order) + 1
    wc = _on(w, breaks, w.order + 1)
    one_minus = -wc
    one_minus[0] += 1.0
    coeffs = _plus(_times(one_minus, _on(ca, breaks, size)), _times(wc, _on(cb, breaks, size)))
    return JointCurve(PiecewisePolynomial(breaks, _trimmed(coeffs)), first.joints)


# ------------------------------------------------------------------------------- layers
def delta(motion: Any) -> JointCurve:
    """The motion less its first pose: an offset to :func:`add` (a nod that starts at 0)."""
    m = as_joint_curve(motion)
    c = m.curve
    coeffs = np.array(c.coeffs)
    coeffs[0] -= c(c.start_s)[0]
    return JointCurve(PiecewisePolynomial(c.breakpoints_s, coeffs, c.periodic), m.joints)


def add(
    base: Any, layer: Any, weight: float = 1.0, mask: Sequence[str] | None = None, offset_s: float = 0.0
) -> JointCurve:
    """``base + weight * layer`` on the layer's joints (those of ``mask`` only, if given), the
    layer starting ``offset_s`` after the base; outside its span an open layer holds its end
    values. The layer is added as it is: a posed motion is an offset after :func:`delta`."""
    return _layered(base, [Layer(layer, "add", _weight(weight), mask, offset_s)])


def override(
    base: Any,
    layer: Any,
    mask: Sequence[str] | None = None,
    offset_s: float = 0.0,
    fade_in_s: float = 0.0,
    fade_out_s: float = 0.0,
    weight: float = 1.0,
    ease: str = "minjerk",
) -> JointCurve:
    """On the layer's joints (or ``mask``'s), the layer takes over from the base while it plays
    (from ``offset_s`` for its span): faded in over ``fade_in_s`` from its start and out over
    ``fade_out_s`` to its end by the ease, ``(1 - w) base + w layer`` with ``w`` up to
    ``weight``. A fade of 0 cuts (the pose jumps unless base and layer agree there)."""
    return _layered(base, [Layer(layer, "override", _weight(weight), mask, offset_s, fade_in_s, fade_out_s, ease)])


@dataclass(frozen=True)
class Layer:
    """One layer of a composition: ``mode`` add or override, as :func:`add` and :func:`override`."""

    motion: Any
    mode: str = "add"
    weight: float = 1.0
    mask: Sequence[str] | None = None
    offset_s: float = 0.0
    fade_in_s: float = 0.0
    fade_out_s: float = 0.0
    ease: str = "minjerk"
    name: str = ""


def compose(base: Any, layers: Sequence[Layer]) -> JointCurve:
    """The base with each layer applied in turn (an add on what is below it, an override over it)."""
    return _layered(base, list(layers))


def _envelope(layer: Layer, curve: PiecewisePolynomial) -> PiecewisePolynomial | None:
    """An override's weight over time (None: constant ``weight``)."""
    fade_in, fade_out = _seconds(layer.fade_in_s, "fade_in_s"), _seconds(layer.fade_out_s, "fade_out_s")
    if curve.periodic:
        if fade_in or fade_out:
            raise InputError("a looping layer plays for as long as the base: it has no fades")
        return None
    if fade_in + fade_out > curve.duration_s + _SAME_S:
        raise InputError(
            f"fade_in_s + fade_out_s ({fade_in + fade_out:g} s) is longer than the layer ({curve.duration_s:g} s)"
        )
    start, end = curve.start_s, curve.end_s
    pieces: list[PiecewisePolynomial] = []
    if fade_in > 0:
        pieces.append(_ease(layer.ease, start, fade_in))
    if fade_out > 0:
        down = _ease(layer.ease, end - fade_out, fade_out)
        pieces.append(
            PiecewisePolynomial(down.breakpoints_s, np.concatenate([1.0 - down.coeffs[:1], -down.coeffs[1:]]))
        )
    # the weight is 0 outside the layer's span, 1 inside but for the fades: a product of steps
    # would jump, so the envelope is built on the layer's span and cut to 0 outside it
    breaks = _union(start, end, *pieces)
    env = np.zeros((max([p.order for p in pieces], default=0) + 1, breaks.size - 1, 1))
    env[0] = 1.0
    for piece in pieces:
        env = _times(env, _on(piece, breaks, piece.order + 1))
    return PiecewisePolynomial(breaks, _trimmed(env))


def _widened(coeffs: FloatArray, size: int) -> FloatArray:
    """``coeffs`` with room for ``size`` powers (zeros above its own)."""
    if coeffs.shape[0] >= size:
        return coeffs
    out = np.zeros((size, *coeffs.shape[1:]))
    out[: coeffs.shape[0]] = coeffs
    return out


def stages(base: Any, layers: Sequence[Layer]) -> list[JointCurve]:
    """The base with its first layer applied, then its first two, ... up to all of them: one
    composition, each step kept (``check_layers`` and ``plot`` look at every step)."""
    b = as_joint_curve(base)
    placed: list[tuple[Layer, PiecewisePolynomial, list[int], PiecewisePolynomial | None]] = []
    for layer in layers:
        if layer.mode not in ("add", "override"):
            raise InputError(f"a layer's mode is add or override, got {layer.mode!r}")
        m = as_joint_curve(layer.motion)
        names = _masked(m, layer.mask)
        columns = _columns(b, names, f"layer {layer.name or len(placed) + 1}")
        curve = _shifted(_columns_of(m.curve, m.joints, names), _seconds(layer.offset_s, "offset_s"))
        envelope = _envelope(layer, curve) if layer.mode == "override" else None
        placed.append((layer, curve, columns, envelope))
    loop = _loops(b.curve, [c for _, c, _, _ in placed])
    lo, hi = b.curve.start_s, b.curve.end_s
    breaks = _union(lo, hi, b.curve, *(c for _, c, _, _ in placed), *(e for *_, e in placed if e is not None))
    total = _on(b.curve, breaks, b.curve.order + 1)
    steps = []
    for layer, curve, columns, envelope in placed:
        values = _on(curve, breaks, curve.order + 1)
        if layer.mode == "add":
            total = _widened(total, values.shape[0])
            total[: values.shape[0], :, columns] += layer.weight * values
        else:
            if envelope is None:
                w = np.full((1, breaks.size - 1, 1), layer.weight)
            else:
                w = layer.weight * _on(envelope, breaks, envelope.order + 1)
                starts = breaks[:-1]
                w[:, (starts < curve.start_s - _SAME_S) | (starts >= curve.end_s - _SAME_S)] = 0.0
            one_minus = -w
            one_minus[0] += 1.0
            mixed = _plus(_times(one_minus, total[:, :, columns]), _times(w, values))
            total = _widened(total, mixed.shape[0])
            total[:, :, columns] = 0.0
            total[: mixed.shape[0], :, columns] = mixed
        steps.append(JointCurve(PiecewisePolynomial(breaks, _trimmed(total), loop), b.joints))
    return steps


def _layered(base: Any, layers: list[Layer]) -> JointCurve:
    composed = stages(base, layers)
    return composed[-1] if composed else as_joint_curve(base)


@dataclass(frozen=True)
class LayerReport:
    """The limit check of a composition, layer by layer: ``breaking`` is the first layer whose
    addition breaks a limit (0: the base itself; None: every limit holds), ``report`` the check
    of the composition up to it (or of the whole)."""

    breaking: int | None
    name: str
    report: LimitReport


def check_layers(base: Any, layers: Sequence[Layer], limits: JointLimits) -> LayerReport:
    """Check the base, then the base with each layer added in turn, exactly; the first that
    breaks a limit is named (its 1-based place, or its ``name``)."""
    b = as_joint_curve(base)
    chosen = limits.select(b.joints)
    for k, composed in enumerate([b, *stages(b, layers)]):
        report = check_limits(composed.curve, chosen)
        if not report.ok:
            name = "the base" if k == 0 else (layers[k - 1].name or f"layer {k}")
            return LayerReport(k, name, report)
    return LayerReport(None, "", report)


# --------------------------------------------------------------------------- procedural
def oscillator_segments(tolerance: float) -> int:
    """Segments a period for a quintic Hermite sine within ``tolerance`` of unit amplitude: the
    interpolation error of a quintic matching value, slope and curvature at both ends of a
    segment of length h is ``f''''''(x) / 6! (t - a)^3 (t - b)^3``, at most ``A w^6 h^6 / 46080``,
    so ``(2 pi / n)^6 / 46080 <= tolerance``."""
    return max(4, math.ceil(2 * math.pi / (46080.0 * tolerance) ** (1 / 6)))


def oscillator(
    joints: Sequence[str],
    amplitude_rad: ArrayLike,
    period_s: float,
    phase_rad: ArrayLike = 0.0,
    tolerance_rad: float = OSCILLATOR_TOLERANCE_RAD,
) -> JointCurve:
    """``amplitude sin(2 pi t / period + phase)`` on each joint, a loop of one period: a C2
    piecewise quintic that matches the sine's value, velocity and acceleration at its knots and
    is within ``tolerance_rad`` of it everywhere (:func:`oscillator_segments` says why)."""
    names = tuple(joints)
    if not names:
        raise InputError("an oscillator needs at least one joint")
    period = _seconds(period_s, "period_s", positive=True)
    amp = np.broadcast_to(np.asarray(amplitude_rad, dtype=np.float64), (len(names),))
    phase = np.broadcast_to(np.asarray(phase_rad, dtype=np.float64), (len(names),))
    tol = real(tolerance_rad, "tolerance_rad")
    if not (np.all(np.isfinite(amp)) and np.all(np.isfinite(phase)) and math.isfinite(tol) and tol > 0):
        raise InputError("amplitude_rad, phase_rad and tolerance_rad must be finite, the tolerance > 0")
    top = float(np.max(np.abs(amp)))
    n = oscillator_segments(tol / top) if top > 0 else 4
    t = np.linspace(0.0, period, n + 1)
    omega = 2 * math.pi / period
    angle = omega * t[:, None] + phase[None, :]
    keys = Keyframes(t, amp * np.sin(angle), periodic=True)
    curve = quintic_segments(keys, amp * omega * np.cos(angle), -amp * omega**2 * np.sin(angle))
    return JointCurve(curve, names)


def noise(
    joints: Sequence[str], amplitude_rad: ArrayLike, smoothness_s: float, period_s: float, seed: int = 0
) -> JointCurve:
    """Seeded smooth noise, a loop of ``period_s``: a periodic cubic spline (C2) through random
    poses ``smoothness_s`` apart, each uniform in ``[-amplitude, amplitude]`` (the spline may
    swing a little past them between keys; the exact check sees it). The same seed gives the
    same curve."""
    names = tuple(joints)
    if not names:
        raise InputError("noise needs at least one joint")
    smooth = _seconds(smoothness_s, "smoothness_s", positive=True)
    period = _seconds(period_s, "period_s", positive=True)
    keys = max(3, round(period / smooth))
    amp = np.broadcast_to(np.asarray(amplitude_rad, dtype=np.float64), (len(names),))
    if not np.all(np.isfinite(amp)):
        raise InputError("amplitude_rad must be finite")
    rng = np.random.default_rng(seed)
    poses = rng.uniform(-1.0, 1.0, (keys, len(names))) * amp
    times = np.linspace(0.0, period, keys + 1)[:-1]
    curve = interpolate(times, poses, "natural", periodic=True, period_s=period)
    return JointCurve(curve, names)


# ------------------------------------------------------------------------------ mirror
@dataclass(frozen=True)
class MirrorMap:
    """How a robot mirrors: each joint's counterpart (itself for a centre joint) and whether its
    angle changes sign on the way (as robot.toml declares it, once a pair)."""

    partner: dict[str, str]
    flips: dict[str, bool]


def mirror(motion: Any, mirroring: MirrorMap) -> JointCurve:
    """Left and right swapped: each column goes to its joint's counterpart, negated where the
    pair flips. Mirroring twice is the motion itself. Every joint the motion drives must have a
    counterpart that it drives too."""
    m = as_joint_curve(motion)
    missing = [n for n in m.joints if n not in mirroring.partner]
    if missing:
        raise InputError(f"no mirror declared for {', '.join(repr(n) for n in missing)} (robot.toml: mirror = ...)")
    alone = [n for n in m.joints if mirroring.partner[n] not in m.joints]
    if alone:
        raise InputError(
            f"the motion drives {', '.join(repr(n) for n in alone)} but not their counterparts "
            f"({', '.join(repr(mirroring.partner[n]) for n in alone)}): a mirror would leave them to nobody"
        )
    source = [m.joints.index(mirroring.partner[n]) for n in m.joints]
    signs = np.array([-1.0 if mirroring.flips[n] else 1.0 for n in m.joints])
    coeffs = m.curve.coeffs[:, :, source] * signs
    return JointCurve(PiecewisePolynomial(m.curve.breakpoints_s, coeffs, m.curve.periodic), m.joints)


__all__ = [
    "OSCILLATOR_TOLERANCE_RAD",
    "Layer",
    "LayerReport",
    "MirrorMap",
    "add",
    "as_joint_curve",
    "blend",
    "check_layers",
    "compose",
    "concat",
    "crossfade",
    "delta",
    "mirror",
    "noise",
    "oscillator",
    "oscillator_segments",
    "override",
    "reverse",
    "slice",
    "speed_timing",
    "stages",
    "starting_at",
    "time_scale",
    "warp",
]
