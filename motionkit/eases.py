"""Timed moves with an ease curve: ``minjerk``, ``linear``, ``ease-in-out``, ``cartoon``.

An ease is a shape ``s(u)`` on ``u`` in [0, 1], from 0 to 1, at rest at both ends (velocity,
acceleration and jerk 0 where the shape allows). A timed move from rest at ``p0`` to rest at
``p1`` over ``T`` seconds is ``q(t) = p0 + (p1 - p0) s(t / T)``.

A move begun while the robot moves (velocity ``v0``, acceleration ``a0``) cannot follow the
shape from its first instant. Its own motion dies away instead in a stop to rest, ``b(t)``, the
move generator's, planned within half the acceleration limits (from ``p0`` to ``pb``), and the ease carries
the rest of the way: ``q(t) = b(t) + (p1 - pb) s(t / T)``. Position, velocity and acceleration
are continuous at the start (``s`` starts at rest), the move arrives at rest at ``p1`` at ``T``,
and the shape is the ease's once the stop is over (a fraction of a second). The move is checked
exactly against the limits and stretched until it passes: stretching shrinks the ease's share
of every peak and leaves the stop's, which keeps the limits by itself, so the search converges.
(A correction that scales with ``T``, such as quintic Hermite terms ``T v0 h1(t / T)``, grows
with the stretch and need not.)

- ``minjerk``: the minimum-jerk profile ``10u^3 - 15u^4 + 6u^5`` (Flash and Hogan, 1985).
- ``linear``: constant speed, with minimum-jerk blends on the first and last 15 %.
- ``ease-in-out``: the septic smoother step ``35u^4 - 84u^5 + 70u^6 - 20u^7`` (rest in jerk too:
  a slower start and end than minjerk).
- ``cartoon``: anticipation and overshoot, as animators draw them ("The Illusion of Life",
  Thomas and Johnston, 1981): back by 8 % of the move first, past the target by 8 %, then
  settling, each stretch minimum-jerk. Where that would leave a joint's range, the anticipation
  and overshoot shrink until it does not.
"""

from __future__ import annotations

import numpy as np

from motionkit.curve import FloatArray, PiecewisePolynomial, join
from motionkit.errors import LimitError
from motionkit.families.keyframes import Keyframes
from motionkit.families.quintic import quintic_segments
from motionkit.limits import JointLimits, check_limits
from motionkit.moves import JointState, MoveGenerator

EASES = ("minjerk", "linear", "ease-in-out", "cartoon")


class StrictTimingError(LimitError):
    """A strict timed move that the limits would have to change (a longer move, less overshoot)."""


_LINEAR_BLEND = 0.15  # of the move, at each end
_CARTOON = 0.08  # anticipation and overshoot, of the move
_STRETCHES = 16


def _rest_to_rest(times: list[float], values: list[float], velocities: list[float]) -> PiecewisePolynomial:
    """A one-joint quintic through ``values`` at ``times`` with those velocities, no acceleration."""
    keys = Keyframes(np.array(times), np.array(values)[:, None], periodic=False)
    v = np.array(velocities)[:, None]
    return quintic_segments(keys, v, np.zeros_like(v))


def shape(ease: str, amplitude: float = _CARTOON) -> PiecewisePolynomial:
    """The ease ``s(u)`` as a one-joint curve on [0, 1]."""
    if ease == "minjerk":
        return PiecewisePolynomial(np.array([0.0, 1.0]), np.array([0, 0, 0, 10, -15, 6.0])[:, None, None])
    if ease == "ease-in-out":
        return PiecewisePolynomial(np.array([0.0, 1.0]), np.array([0, 0, 0, 0, 35, -84, 70, -20.0])[:, None, None])
    if ease == "linear":
        b = _LINEAR_BLEND
        speed = 1.0 / (1.0 - b)  # a minimum-jerk speed ramp over b covers speed * b / 2
        ramp = speed * b / 2
        return _rest_to_rest([0.0, b, 1.0 - b, 1.0], [0.0, ramp, 1.0 - ramp, 1.0], [0.0, speed, speed, 0.0])
    if ease == "cartoon":
        a = amplitude
        return _rest_to_rest([0.0, 0.2, 0.8, 1.0], [0.0, -a, 1.0 + a, 1.0], [0.0, 0.0, 0.0, 0.0])
    raise LimitError(f"unknown ease {ease!r}; choose one of {', '.join(EASES)}")


# The start's own motion (a timed move begun while the robot moves) dies away in a stop to rest
# planned within a share of the acceleration and jerk limits (a start beyond it is brought inside
# first), the ease added to it having the rest: half, or more where that stop would leave a
# joint's range (a harder stop goes less far).
_MOMENTUM_SHARES = (0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0)
_SAME_S = 1e-12  # breakpoints of the ease and the stop closer than this are one


def _momentum(start: FloatArray, limits: JointLimits, shares: list[float]) -> PiecewisePolynomial | None:
    """The stop to rest from ``start`` ((3, joints): p, v, a) within the first of ``shares`` of
    the limits that has one (a state beyond that share is first brought back inside it), the
    shares tried taken off the list; None from rest. LimitError where none has a stop that
    keeps every joint inside its range."""
    state = JointState.from_array(start)
    if state.is_at_rest:
        return None
    while True:
        try:
            return MoveGenerator(limits.acceleration_share(shares.pop(0))).stop(state)
        except LimitError:
            if not shares:
                raise


def _held(curve: PiecewisePolynomial, end_s: float) -> PiecewisePolynomial:
    """``curve`` (ending at rest) held at its last position until ``end_s``."""
    if curve.end_s >= end_s - _SAME_S:
        return curve
    last = curve(curve.end_s)[0]
    return join([curve, PiecewisePolynomial(np.array([0.0, end_s - curve.end_s]), last[None, None, :])])


def eased_curve(
    p0: FloatArray, p1: FloatArray, duration_s: float, s: PiecewisePolynomial, momentum: PiecewisePolynomial | None
) -> PiecewisePolynomial:
    """The timed move of the module docstring: from ``p0`` (joints,), or from the stop
    ``momentum`` (from ``p0``, at loop time 0), to rest at ``p1`` at ``duration_s`` with the
    shape ``s``; it ends at ``duration_s`` or where the stop does, the later."""
    T = float(duration_s)
    stopped = p0 if momentum is None else momentum(momentum.end_s)[0]
    delta = p1 - stopped
    shape = s.time_scaled(T)  # s(t / T)
    coeffs = delta[None, None, :] * shape.coeffs
    coeffs[0] += stopped[None, :]
    ease = PiecewisePolynomial(shape.breakpoints_s, coeffs)
    if momentum is None:
        return ease
    end_s = max(T, momentum.end_s)
    ease, momentum = _held(ease, end_s), _held(momentum, end_s)
    breaks = np.union1d(ease.breakpoints_s, momentum.breakpoints_s)
    breaks = breaks[np.concatenate([np.diff(breaks) > _SAME_S, [True]])]
    breaks[-1] = end_s
    total = ease.coefficients_on(breaks)
    brake = momentum.coefficients_on(breaks)
    total[: brake.shape[0]] += brake
    total[0] -= stopped[None, :]  # each carries the stop's end position: once is enough
    return PiecewisePolynomial(breaks, total)


def eased(
    start: FloatArray,
    target: FloatArray,
    limits: JointLimits,
    duration_s: float,
    ease: str = "minjerk",
    *,
    amount: float = _CARTOON,
    strict: bool = False,
) -> tuple[PiecewisePolynomial, str]:
    """A timed move from ``start`` ((3, joints): p, v, a) to rest at ``target`` over
    ``duration_s`` with ``ease``, within the limits (stretched where it must be); and a note
    saying what changed ("" when nothing did). ``amount``: the cartoon ease's anticipation and
    overshoot, a fraction of the move. ``strict``: nothing may change; where the limits need a
    longer move or a smaller amount, LimitError saying what they need.

    From a moving start, the start's own motion dies away in a stop to rest (half the limits'
    worth, or all of them near a joint's range) that the ease is added to, aimed so that the two
    arrive together at ``target``: position, velocity and acceleration are continuous at the
    start, the ease's shape holds once the stop is over, and stretching the move shrinks the
    ease's share only, so the search converges on the stop's own, which keeps the limits.

    Raises LimitError where no stretch keeps a joint inside its position range (a start moving
    fast towards a limit): the caller falls back to the move generator's own move.
    """
    p0 = np.asarray(start[0], dtype=np.float64)
    p1 = np.asarray(target, dtype=np.float64)
    amplitude, notes = float(amount), []
    shares = list(_MOMENTUM_SHARES)
    momentum = _momentum(start, limits, shares)
    T = float(duration_s) if momentum is None else max(float(duration_s), momentum.end_s)
    report = None
    for _ in range(_STRETCHES):
        curve = eased_curve(p0, p1, T, shape(ease, amplitude), momentum)
        report = check_limits(curve, limits)
        if report.ok:
            if duration_s * (1 + 1e-9) < T:
                notes.append(f"stretched from {duration_s:.3f} s to {T:.3f} s to keep the limits")
            if strict and notes:
                raise StrictTimingError(f"strict timing: the {ease} move cannot be kept as asked: {'; '.join(notes)}")
            return curve, "; ".join(notes)
        if any(v.quantity == "position" for v in report.violations):
            if ease == "cartoon" and amplitude > 1e-3:
                amplitude /= 2  # less anticipation and overshoot, not more time
                notes = [f"anticipation and overshoot cut to {amplitude:.1%} to stay inside the range"]
                continue
            if momentum is not None and shares:  # the start's own stop, harder: less far
                momentum = _momentum(start, limits, shares)
                assert momentum is not None
                T = max(T, momentum.end_s)
                continue
            break  # the path is the shape's and the stop's: time does not move it
        # the ease's share of a peak shrinks as 1/T^k, the stop's not at all: square the ratio
        # where there is a stop, so the search does not crawl onto it
        ratio = max(report.stretch(limits), 1.02)
        T *= (ratio if momentum is None else ratio * ratio) * (1 + 1e-9)
    assert report is not None
    raise LimitError(f"no {ease} move of {duration_s:g} s or longer keeps the limits: {report.violations[0]}")


__all__ = ["EASES", "StrictTimingError", "eased", "eased_curve", "shape"]
