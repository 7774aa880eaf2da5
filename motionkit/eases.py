"""Timed moves with an ease curve: ``minjerk``, ``linear``, ``ease-in-out``, ``cartoon``.

An ease is a shape ``s(u)`` on ``u`` in [0, 1], from 0 to 1, at rest at both ends (velocity,
acceleration and jerk 0 where the shape allows). A timed move from a start state to a target at
rest, over ``T`` seconds, is

    q(t) = p0 + (p1 - p0) s(t / T) + T v0 h1(t / T) + T^2 a0 h2(t / T)

where ``h1`` and ``h2`` are the quintic Hermite functions that carry the start's own velocity
``v0`` and acceleration ``a0`` (h1'(0) = 1, h2''(0) = 1) and vanish, with their first two
derivatives, at the end: so a move that begins while the robot moves is continuous in position,
velocity and acceleration, and still arrives at rest. The move is checked exactly against the
limits and stretched (uniformly, by the exact ratios of its peaks) until it passes.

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

import math

import numpy as np

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import LimitError
from motionkit.families.keyframes import Keyframes
from motionkit.families.quintic import quintic_segments
from motionkit.limits import JointLimits, check_limits

EASES = ("minjerk", "linear", "ease-in-out", "cartoon")


class StrictTimingError(LimitError):
    """A strict timed move that the limits would have to change (a longer move, less overshoot)."""


_LINEAR_BLEND = 0.15  # of the move, at each end
_CARTOON = 0.08  # anticipation and overshoot, of the move
_STRETCHES = 16
_FACTORIALS = np.array([math.factorial(k) for k in range(8)], dtype=np.float64)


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


# the quintic Hermite functions that carry a start velocity (h1) and acceleration (h2) away
_H1 = np.array([0.0, 1.0, 0.0, -6.0, 8.0, -3.0])
_H2 = np.array([0.0, 0.0, 0.5, -1.5, 1.5, -0.5])


def _taylor(coeffs: FloatArray, at: FloatArray, size: int) -> FloatArray:
    """Coefficients (size, points) of the polynomial ``coeffs`` (lowest first) re-expanded at
    each point ``at``."""
    out = np.zeros((size, at.size))
    poly: FloatArray = coeffs.copy()
    for k in range(min(size, poly.size)):
        out[k] = np.polynomial.polynomial.polyval(at, poly) / _FACTORIALS[k]
        poly = np.asarray(np.polynomial.polynomial.polyder(poly), dtype=np.float64)
    return out


def eased_curve(
    p0: FloatArray, v0: FloatArray, a0: FloatArray, p1: FloatArray, duration_s: float, s: PiecewisePolynomial
) -> PiecewisePolynomial:
    """The timed move of the module docstring, each argument (joints,) but the shape ``s``."""
    T = float(duration_s)
    breaks = s.breakpoints_s  # in u
    size = max(s.order + 1, 6)
    shape_coeffs = np.zeros((size, s.segments))
    shape_coeffs[: s.order + 1] = s.coeffs[:, :, 0]
    h1, h2 = _taylor(_H1, breaks[:-1], size), _taylor(_H2, breaks[:-1], size)  # (size, segments)
    delta = p1 - p0
    in_u = (
        delta[None, None, :] * shape_coeffs[:, :, None]
        + (T * v0)[None, None, :] * h1[:, :, None]
        + (T * T * a0)[None, None, :] * h2[:, :, None]
    )
    in_u[0] += p0[None, :]
    scale = T ** -np.arange(size, dtype=np.float64)  # from u to t = T u
    return PiecewisePolynomial(breaks * T, in_u * scale[:, None, None])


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

    Raises LimitError where no stretch keeps a joint inside its position range (a start moving
    fast towards a limit): the caller falls back to the move generator's own move.
    """
    p0, v0, a0 = (np.asarray(row, dtype=np.float64) for row in start)
    p1 = np.asarray(target, dtype=np.float64)
    amplitude, T, notes = float(amount), float(duration_s), []
    for _ in range(_STRETCHES):
        curve = eased_curve(p0, v0, a0, p1, T, shape(ease, amplitude))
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
            if not (np.any(v0) or np.any(a0)):
                break  # from rest the path is the shape's: time does not move it
        T *= max(report.stretch(limits), 1.02) * (1 + 1e-9)
    raise LimitError(f"no {ease} move of {duration_s:g} s or longer keeps the limits: {report.violations[0]}")


__all__ = ["EASES", "StrictTimingError", "eased", "eased_curve", "shape"]
