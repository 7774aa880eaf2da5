"""Setpoint streams: a curve sampled at a fixed rate, lazily or all at once.

Setpoint ``k`` is at ``t = k / rate_hz``, computed from the integer ``k`` every time, so an hour
of streaming drifts by nothing. Evaluation happens in vectorised chunks; a stream holds one
chunk at a time, so it runs forever in constant memory.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import InputError
from motionkit.numbers import real

CHUNK = 512
# Setpoint rates, inclusive: one every eleven days to a million a second.
RATE_RANGE_HZ = (1e-6, 1e6)

# sample() holds every setpoint at once: position, velocity and acceleration of every joint, 8 bytes
# each; this many values of each (2.4 GB for the three) at most. stream() has no bound.
MAX_SAMPLE_VALUES = 100_000_000


@dataclass(frozen=True, slots=True)
class Setpoint:
    """One timed setpoint; arrays are (joints,) and read-only.

    ``t_s`` counts from the start of the stream (the curve's first breakpoint).
    """

    t_s: float
    positions_rad: FloatArray
    velocities_rad_s: FloatArray
    accelerations_rad_s2: FloatArray


@dataclass(frozen=True, eq=False)
class Samples:
    """A whole curve sampled at once: ``t_s`` (n,), the others (n, joints)."""

    t_s: FloatArray
    positions_rad: FloatArray
    velocities_rad_s: FloatArray
    accelerations_rad_s2: FloatArray


def check_loops(
    periodic: bool, loops: int | None, option: str = "loops=", forever: str = "loops=None (forever)"
) -> None:
    """The one check of how often a motion is to run, for the library and the command line
    alike: ``loops`` a whole number >= 1, or None (forever); more than once, or forever, only
    for a loop (``periodic``). ``option`` and ``forever`` name the argument in the message, as
    the caller's user gives it (``--loops ``, ``--forever`` at the command line).

    Raises
    ------
    InputError
        Naming the argument.
    """
    if loops is None:
        if not periodic:
            raise InputError(f"{forever} needs a looping motion; this one plays once")
        return
    if isinstance(loops, bool) or not isinstance(loops, int | np.integer) or loops < 1:
        raise InputError(f"loops must be a whole number >= 1 (or None: forever), got {loops!r}")
    if loops > 1 and not periodic:
        raise InputError(f"{option}{loops} needs a looping motion; this one plays once")


def _count(curve: PiecewisePolynomial, rate_hz: float, loops: int | None) -> int | None:
    """Number of setpoints, end included: ``floor(duration * rate) + 1`` (None = forever)."""
    rate_hz = real(rate_hz, "rate_hz")
    if not RATE_RANGE_HZ[0] <= rate_hz <= RATE_RANGE_HZ[1]:
        raise InputError(f"rate_hz is {rate_hz:g}; allowed {RATE_RANGE_HZ[0]:g}..{RATE_RANGE_HZ[1]:g} Hz")
    check_loops(curve.periodic, loops)
    if loops is None:
        return None
    # the small slack keeps an end that is a whole number of periods from rounding away
    return math.floor(curve.duration_s * loops * rate_hz * (1 + 1e-12)) + 1


def stream(curve: PiecewisePolynomial, rate_hz: float, loops: int | None = 1) -> Iterator[Setpoint]:
    """Yield :class:`Setpoint` at ``t = k / rate_hz`` for ``k = 0, 1, ...``.

    An open curve streams once, from its start to its end (the end included when it falls on
    the grid). A periodic curve streams ``loops`` periods (``None``: forever).
    """
    total = _count(curve, rate_hz, loops)
    rate_hz = float(rate_hz)
    start = curve.start_s
    ks: Iterator[int] = itertools.count(0, CHUNK) if total is None else iter(range(0, total, CHUNK))
    for first in ks:
        stop = first + CHUNK if total is None else min(first + CHUNK, total)
        t = np.arange(first, stop, dtype=np.float64) / rate_hz
        pva = curve.evaluate(start + t, (0, 1, 2))
        pva.setflags(write=False)
        positions, velocities, accelerations = pva
        for i, t_s in enumerate(t.tolist()):
            yield Setpoint(t_s, positions[i], velocities[i], accelerations[i])


def sample(curve: PiecewisePolynomial, rate_hz: float, loops: int = 1) -> Samples:
    """Every setpoint of :func:`stream` as arrays, for export and plots."""
    if loops is None:
        raise InputError("sample() needs a number of loops (it holds every setpoint); stream() plays forever")
    total = _count(curve, rate_hz, loops)
    assert total is not None  # loops is a number
    if total * curve.joints > MAX_SAMPLE_VALUES:
        count = f"{total:,}" if total < 10**15 else f"{float(total):.3g}"
        raise InputError(
            f"sampling {curve.duration_s * loops:g} s at {rate_hz:g} Hz would hold {count} setpoints of "
            f"{curve.joints} joints in memory at once, more than {MAX_SAMPLE_VALUES:,} values; lower the rate, "
            "or stream() them one by one"
        )
    t = np.arange(total, dtype=np.float64) / rate_hz
    positions, velocities, accelerations = curve.evaluate(curve.start_s + t, (0, 1, 2))
    return Samples(t, positions, velocities, accelerations)
