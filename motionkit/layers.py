"""Layers on a live robot: motions added on top of whatever it does, proven before they start.

A live layer is a curve on some of the robot's joints, added to the goals every cycle with a
weight that changes only along eased envelopes (a fade in, a new weight, a fade out). Each
cycle's work is one product for all the layers (:class:`LayerSum`) and the product rule;
everything that could break a limit is decided before, in the planning thread (DESIGN.md,
invariant 6):

- A layer starts (or changes weight) only if the moves already on the timeline and every layer,
  each at its peak, stay within the limits together (:func:`prove`): the triangle inequality
  makes that a proof for every instant, whatever the phases.
- While layers run, the moves planned for the robot are planned within what the layers leave
  (:func:`headroom`): the limits less the layers' peaks. So a goto beside a breathing layer
  keeps the limits for the sum.
- A stop to rest, a gap in the goals and a tripped watchdog take the robot from its commanded
  state (the base and the layers summed) and end the layers there: the stop is planned from the
  sum, within the full limits.

Radians and seconds; times are loop times.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from motionkit.compose import _on, _shifted, _times, _union
from motionkit.curve import FloatArray, PiecewisePolynomial, locate
from motionkit.errors import LimitError
from motionkit.limits import JointLimits, position_range, segment_peaks

AT_REST = 1e-9  # a one-shot layer ends at rest: |velocity| and |acceleration| at its end below this
SHORTEST_FADE_S = 0.05
_LONGEST_FADE_S = 60.0


@dataclass(frozen=True)
class Peaks:
    """How far something moves the joints, per joint (robot order): its lowest and highest
    position (an offset, for a layer) and its largest |velocity|, |acceleration| and |jerk|."""

    low_rad: FloatArray
    high_rad: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray

    @staticmethod
    def none(joints: int) -> Peaks:
        zero = np.zeros(joints)
        return Peaks(zero, zero, zero, zero, zero)

    def __add__(self, other: Peaks) -> Peaks:
        return Peaks(
            self.low_rad + other.low_rad,
            self.high_rad + other.high_rad,
            self.velocity + other.velocity,
            self.acceleration + other.acceleration,
            self.jerk + other.jerk,
        )

    def widest(self, other: Peaks) -> Peaks:
        """The larger reach of the two, quantity by quantity."""
        return Peaks(
            np.minimum(self.low_rad, other.low_rad),
            np.maximum(self.high_rad, other.high_rad),
            np.maximum(self.velocity, other.velocity),
            np.maximum(self.acceleration, other.acceleration),
            np.maximum(self.jerk, other.jerk),
        )

    def spread(self) -> Peaks:
        """The lowest below 0 and the highest above 0 only (an offset's reach either way)."""
        return Peaks(np.minimum(self.low_rad, 0.0), np.maximum(self.high_rad, 0.0), *self._rates())

    def _rates(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        return self.velocity, self.acceleration, self.jerk


def curve_peaks(curve: PiecewisePolynomial, columns: NDArray[np.intp], joints: int) -> Peaks:
    """The exact peaks of ``curve`` (a loop: over one period), its columns placed at ``columns``."""
    out = Peaks.none(joints)
    low, _, high, _ = position_range(curve)
    rates = [segment_peaks(curve, d)[0].max(axis=0) for d in (1, 2, 3)]
    arrays = [out.low_rad.copy(), out.high_rad.copy(), *(np.zeros(joints) for _ in range(3))]
    for array, values in zip(arrays, [low, high, *rates], strict=True):
        array[columns] = values
    return Peaks(*arrays)


@dataclass(frozen=True, eq=False)
class LiveLayer:
    """One layer running on a live robot: ``curve``'s columns added to the joints ``columns``,
    its time ``curve.start_s`` at loop time ``t0_s`` (a loop goes round; a one-shot holds its last
    offset), times ``envelope`` (one column, loop time, held outside its span). The layer is
    over at ``ends_s`` (inf: until faded out). ``peaks``: of its contribution from its last
    change on, which :func:`prove` and :func:`headroom` add up."""

    owner: int
    columns: NDArray[np.intp]
    curve: PiecewisePolynomial
    t0_s: float
    envelope: PiecewisePolynomial
    ends_s: float
    peaks: Peaks
    weight: float  # where the envelope is headed
    fading_out: bool = False
    fade_in_s: float = 0.5  # how long it faded in: after a gap it fades in again as long

    def weight_at(self, t_s: float) -> tuple[float, float, float]:
        """The envelope's value, rate and acceleration at loop time ``t_s`` (0 before it starts,
        the weight it is headed for, at rest, after it ends)."""
        return _Weighing(self).at(t_s)


class _Weighing:
    """A layer's envelope in plain floats, for one time at a time: its breakpoints, and per
    segment the coefficients of its value, its rate and its acceleration (ascending powers)."""

    def __init__(self, layer: LiveLayer) -> None:
        env = layer.envelope
        self.start, self.end, self.weight = env.start_s, env.end_s, layer.weight
        self.breaks = env.break_list
        self.rows: list[tuple[list[float], list[float], list[float]]] = []
        for segment in range(env.segments):
            c = env.coeffs[:, segment, 0].tolist()
            rate = [k * c[k] for k in range(1, len(c))]
            self.rows.append((c, rate, [k * rate[k] for k in range(1, len(rate))]))

    def at(self, t_s: float) -> tuple[float, float, float]:
        if t_s <= self.start:
            return 0.0, 0.0, 0.0
        if t_s >= self.end:
            return self.weight, 0.0, 0.0
        segment, u = locate(self.breaks, False, t_s)
        value, rate, acceleration = self.rows[segment]
        return _horner(value, u), _horner(rate, u), _horner(acceleration, u)


def _horner(coefficients: list[float], u: float) -> float:
    total = 0.0
    for c in reversed(coefficients):
        total = total * u + c
    return total


class LayerSum:
    """The live layers' p, v and a at one loop time, added in one product for all of them (a
    cycle's work: a few scalar steps a layer and a handful of array operations, however many).

    Each layer's state table (the block that takes the powers of its segment's time to p, v and
    a of its joints) is laid, at its columns among ``joints``, into one table of every layer's
    segments; a cycle picks each layer's segment and the powers of its time, takes the states of
    all in one product, and mixes each by its envelope (the product rule: (w q)' = w' q + w q',
    (w q)'' = w'' q + 2 w' q' + w q'') in another."""

    def __init__(self, layers: tuple[LiveLayer, ...], joints: int, reuse: LayerSum | None = None) -> None:
        """``reuse``: an earlier sum whose table holds every one of ``layers``' curves at its
        columns (the same layers, some ended or faded in again after a gap): its table is taken
        as it is, and only the layers' times and envelopes are read again."""
        self.layers = layers
        self.joints = joints
        # (the curves and columns are the earlier sum's own objects, alive while it is)
        laid: dict[tuple[int, int], int] = {}
        if reuse is not None and reuse.joints == joints:
            laid = {(id(o.curve), id(o.columns)): p[0] for o, p in zip(reuse.layers, reuse.plan, strict=True)}
        firsts = [laid.get((id(layer.curve), id(layer.columns)), -1) for layer in layers]
        if reuse is None or -1 in firsts:
            self.size = max((layer.curve.order for layer in layers), default=0) + 1
            table = np.zeros((sum(layer.curve.segments for layer in layers), self.size, 3, joints))
            firsts, at = [], 0
            for layer in layers:
                curve = layer.curve
                own = curve.state_table.reshape(curve.segments, curve.order + 1, 3, curve.joints)
                table[at : at + curve.segments, : curve.order + 1][:, :, :, layer.columns] = own
                firsts.append(at)
                at += curve.segments
            self.table = table.reshape(table.shape[0], self.size, 3 * joints)
        else:
            self.size, self.table = reuse.size, reuse.table
        # per layer, in plain floats: its first row in the table, its curve's breakpoints, whether
        # it loops, its span, its order, the loop time its curve starts at, and its envelope
        self.plan: list[tuple[int, list[float], bool, float, float, int, float, _Weighing]] = []
        for layer, first in zip(layers, firsts, strict=True):
            curve = layer.curve
            breaks = curve.break_list
            offset = curve.start_s - layer.t0_s
            self.plan.append(
                (first, breaks, curve.periodic, breaks[0], breaks[-1], curve.order, offset, _Weighing(layer))
            )

    def add_to(self, state: FloatArray, t_s: float) -> None:
        """Add every layer's p, v and a at loop time ``t_s`` to ``state`` (3, joints), in place."""
        rows: list[int] = []
        powers: list[list[float]] = []  # each layer's powers of its time
        weighted: list[float] = []  # the same times the layer's weight, all in a row, while steady
        mixes: list[list[list[float]]] = []
        steady = True  # every layer at its weight and on its curve: the weights fold into the powers
        size = self.size
        for first, breaks, periodic, start, end, order, offset, weighing in self.plan:
            if t_s <= weighing.start:
                continue  # every envelope starts with a fade in from 0
            w0, w1, w2 = weighing.at(t_s)
            local = t_s + offset
            segment, u = locate(breaks, periodic, local)
            row = [0.0] * size
            power = 1.0
            for k in range(order + 1):
                row[k] = power
                power *= u
            rows.append(first + segment)
            powers.append(row)
            if not periodic and not start < local < end:
                # a one-shot held at its end (it ends at rest), or before its start: its position only
                mixes.append([[w0, 0.0, 0.0], [w1, 0.0, 0.0], [w2, 0.0, 0.0]])
                steady = False
            else:
                mixes.append([[w0, 0.0, 0.0], [w1, w0, 0.0], [w2, 2.0 * w1, w0]])
                steady = steady and w1 == 0.0 and w2 == 0.0
            if steady:
                weighted += [w0 * x for x in row]
        if not rows:
            return
        picked = self.table[rows]
        if steady:  # one product: every layer's weighted powers against its segment's block
            state += (np.array(weighted) @ picked.reshape(-1, 3 * self.joints)).reshape(3, self.joints)
            return
        states = (np.array(powers)[:, None, :] @ picked).reshape(len(rows), 3, self.joints)
        state += (np.array(mixes) @ states).sum(axis=0)


def eased_weight(start: Sequence[float] | FloatArray, target: float, t_s: float, over_s: float) -> PiecewisePolynomial:
    """The quintic from the weight state ``start`` (value, rate, acceleration) at loop time
    ``t_s`` to ``target`` at rest ``over_s`` later: from rest, the minimum-jerk ease."""
    w0, v0, a0 = (float(x) for x in start)
    h, d = over_s, target - w0
    # q(u) = w0 + v0 u + a0/2 u^2 + c3 u^3 + c4 u^4 + c5 u^5 with q(h) = target, q'(h) = q''(h) = 0
    c3 = (20 * d - (12 * v0 + 3 * a0 * h) * h) / (2 * h**3)
    c4 = (-30 * d + (16 * v0 + 3 * a0 * h) * h) / (2 * h**4)
    c5 = (12 * d - (6 * v0 + a0 * h) * h) / (2 * h**5)
    coeffs = np.array([w0, v0, a0 / 2, c3, c4, c5])[:, None, None]
    return PiecewisePolynomial(np.array([t_s, t_s + h]), coeffs)


def joined(old: PiecewisePolynomial, change: PiecewisePolynomial) -> PiecewisePolynomial:
    """An envelope: ``old`` up to where ``change`` starts (held past its own end), then ``change``."""
    at = change.start_s
    if at <= old.start_s:
        return change
    grid = _union(old.start_s, at, old)
    size = max(old.order, change.order) + 1
    before = _on(old, grid, size)
    after = np.zeros((size, 1, 1))
    after[: change.order + 1] = change.coeffs
    return PiecewisePolynomial(np.append(grid, change.end_s), np.concatenate([before, after], axis=1))


def contribution_peaks(layer: LiveLayer, from_s: float, joints: int) -> Peaks:
    """The exact peaks of ``layer``'s contribution (its envelope times its curve) from loop time
    ``from_s`` on: over the envelope's change, its product on the union of both curves' pieces;
    after it, the curve's own peaks times the final weight."""
    curve = _shifted(layer.curve, layer.t0_s - layer.curve.start_s)  # in loop time
    env = layer.envelope
    steady = curve_peaks(curve, layer.columns, joints)
    final = abs(layer.weight)
    held = Peaks(
        np.minimum(layer.weight * steady.low_rad, layer.weight * steady.high_rad),
        np.maximum(layer.weight * steady.low_rad, layer.weight * steady.high_rad),
        final * steady.velocity,
        final * steady.acceleration,
        final * steady.jerk,
    )
    if env.end_s <= from_s:
        return held
    lo, hi = max(from_s, env.start_s), env.end_s
    breaks = _union(lo, hi, curve, env)
    product = _times(_on(env, breaks, env.order + 1), _on(curve, breaks, curve.order + 1))
    return curve_peaks(PiecewisePolynomial(breaks, product), layer.columns, joints).widest(held)


def fade_bound(layer: LiveLayer, joints: int) -> Peaks:
    """What the layer's contribution may reach while it fades in from 0 to its weight over its
    ``fade_in_s``, whatever the phase of its curve then (after a gap it fades in again from
    wherever its curve is): the minimum-jerk weight's peaks (rate 15/8, acceleration 10/sqrt 3,
    jerk 60, times the weight over powers of the time) with the curve's, by the product rule."""
    steady = curve_peaks(layer.curve, layer.columns, joints)
    w, h = abs(layer.weight), layer.fade_in_s
    w1, w2, w3 = w * 1.875 / h, w * (10.0 / math.sqrt(3.0)) / h**2, w * 60.0 / h**3
    reach = np.maximum(np.abs(steady.low_rad), np.abs(steady.high_rad))
    v, a, j = steady.velocity, steady.acceleration, steady.jerk
    return Peaks(
        np.minimum(0.0, np.minimum(layer.weight * steady.low_rad, layer.weight * steady.high_rad)),
        np.maximum(0.0, np.maximum(layer.weight * steady.low_rad, layer.weight * steady.high_rad)),
        w1 * reach + w * v,
        w2 * reach + 2.0 * w1 * v + w * a,
        w3 * reach + 3.0 * w2 * v + 3.0 * w1 * a + w * j,
    )


def faded_in_again(layer: LiveLayer, t_s: float) -> LiveLayer:
    """The layer from 0 again at loop time ``t_s``, fading in to its weight as it first did."""
    envelope = eased_weight(np.zeros(3), layer.weight, t_s, layer.fade_in_s)
    return dataclasses.replace(layer, envelope=envelope)


def reserved(layers: tuple[LiveLayer, ...], joints: int) -> Peaks:
    """What the layers take of the limits together: each one's peaks, added up."""
    total = Peaks.none(joints)
    for layer in layers:
        total = total + layer.peaks.spread()
    return total


def prove(limits: JointLimits, base: Peaks, layers: Peaks) -> str | None:
    """None if the base (the moves on the timeline, as positions) and the layers (offsets), each
    at its peak, stay within ``limits`` together; else what breaks, in degrees, joint by name."""
    names = limits.names or ()
    low, high = base.low_rad + layers.low_rad, base.high_rad + layers.high_rad
    for j, name in enumerate(names):
        if low[j] < limits.min_rad[j] - 1e-12 or high[j] > limits.max_rad[j] + 1e-12:
            reach = low[j] if low[j] < limits.min_rad[j] else high[j]
            edge = limits.min_rad[j] if low[j] < limits.min_rad[j] else limits.max_rad[j]
            below = reach == low[j]
            ours = base.low_rad[j] if below else base.high_rad[j]
            theirs = layers.low_rad[j] if below else layers.high_rad[j]
            return (
                f"{name} would reach {math.degrees(reach):.4g} deg, beyond its limit of {math.degrees(edge):.4g} deg "
                f"(the moves under way reach {math.degrees(ours):.4g}, the layers add {math.degrees(theirs):+.4g})"
            )
    quantities = [("velocity", "deg/s", 1), ("acceleration", "deg/s^2", 2), ("jerk", "deg/s^3", 3)]
    for quantity, unit, derivative in quantities:
        bound = limits.bound(derivative)
        if bound is None:
            continue
        ours, theirs = getattr(base, quantity), getattr(layers, quantity)
        over = ours + theirs - bound * (1.0 + 1e-12)
        if np.any(over > 0):
            j = int(np.argmax(over / bound))
            return (
                f"{names[j]} would reach {math.degrees(ours[j] + theirs[j]):.4g} {unit}, over its limit of "
                f"{math.degrees(bound[j]):.4g} {unit} (the moves under way {math.degrees(ours[j]):.4g} + "
                f"the layers {math.degrees(theirs[j]):.4g})"
            )
    return None


def headroom(limits: JointLimits, taken: Peaks) -> JointLimits:
    """The limits less what the layers take: what a move planned beside them may use. LimitError
    where the layers leave a joint no room to move."""
    names = limits.names or ()
    low = limits.min_rad - taken.low_rad  # an offset below 0 raises the lowest position a move may reach
    high = limits.max_rad - taken.high_rad
    velocity = limits.max_velocity_rad_s - taken.velocity
    acceleration = limits.max_acceleration_rad_s2 - taken.acceleration
    jerk = None if limits.max_jerk_rad_s3 is None else limits.max_jerk_rad_s3 - taken.jerk
    for j, name in enumerate(names):
        small = [
            velocity[j] < 0.01 * limits.max_velocity_rad_s[j],
            acceleration[j] < 0.01 * limits.max_acceleration_rad_s2[j],
            high[j] - low[j] < 1e-3,
        ]
        if jerk is not None and limits.max_jerk_rad_s3 is not None:
            small.append(jerk[j] < 0.01 * limits.max_jerk_rad_s3[j])
        if any(small):
            raise LimitError(f"the layers would leave {name} less than 1 % of its limits to move in")
    return JointLimits(low, high, velocity, acceleration, jerk, names)


def timeline_peaks(curves: list[PiecewisePolynomial], joints: int) -> Peaks:
    """The peaks of the pieces still to run (each whole: a little more than from now on)."""
    every = np.arange(joints)
    total: Peaks | None = None
    for curve in curves:
        p = curve_peaks(curve, every, joints)
        total = p if total is None else total.widest(p)
    return total if total is not None else Peaks.none(joints)


def fade_time(
    make: Callable[[float], Peaks], limits: JointLimits, base: Peaks, others: Peaks, asked_s: float | None
) -> tuple[float, str | None]:
    """The shortest fade from ``asked_s`` (None: :data:`SHORTEST_FADE_S`) that ``prove`` passes,
    doubling: ``make(over_s)`` gives the layer's peaks for a fade that long. Returns the time and,
    where it is not the one asked for, why; LimitError where no fade up to a minute fits."""
    over = SHORTEST_FADE_S if asked_s is None else asked_s
    first_problem: str | None = None
    while over <= _LONGEST_FADE_S:
        problem = prove(limits, base, others + make(over))
        if problem is None:
            if first_problem is None or asked_s is None:
                return over, None
            return over, f"over {over:.3g} s instead of {asked_s:g} s: faster, {first_problem}"
        first_problem = first_problem or problem
        over *= 2.0
    raise LimitError(f"no fade up to {_LONGEST_FADE_S:g} s keeps the limits: {first_problem}")


__all__ = [
    "AT_REST",
    "SHORTEST_FADE_S",
    "LiveLayer",
    "Peaks",
    "contribution_peaks",
    "curve_peaks",
    "eased_weight",
    "fade_bound",
    "fade_time",
    "faded_in_again",
    "headroom",
    "joined",
    "prove",
    "reserved",
    "timeline_peaks",
]
