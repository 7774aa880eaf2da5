"""Interpolation families: each a function from keyframes to a PiecewisePolynomial.

:func:`interpolate` is the front door: it validates the keyframes once and dispatches by name.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

from numpy.typing import ArrayLike

from motionkit.curve import PiecewisePolynomial
from motionkit.errors import KeyframeError
from motionkit.families.bspline import bspline, bspline_interpolating
from motionkit.families.cubic import clamped, natural, not_a_knot
from motionkit.families.keyframes import Keyframes, make_keyframes
from motionkit.families.local import bezier, blended_parabolas, catmull_rom, hermite, kochanek_bartels, linear
from motionkit.families.monotone import monotone
from motionkit.families.polynomial import four_point, lagrange
from motionkit.families.quintic import quintic

Family = Callable[..., PiecewisePolynomial]

METHODS: dict[str, Family] = {
    "linear": linear,
    "hermite": hermite,
    "catmull-rom": catmull_rom,
    "kochanek-bartels": kochanek_bartels,
    "bezier": bezier,
    "b-spline": bspline,
    "b-spline-interpolating": bspline_interpolating,
    "natural": natural,
    "clamped": clamped,
    "not-a-knot": not_a_knot,
    "quintic": quintic,
    "monotone": monotone,
    "lagrange": lagrange,
    "four-point": four_point,
    "blended-parabolas": blended_parabolas,
}

# Families whose curve passes through every keyframe (the others approximate).
INTERPOLATING = frozenset(METHODS) - {"b-spline"}


def methods() -> dict[str, dict[str, bool]]:
    """Every interpolation method by name, with its options, each mapped to whether it is
    required (``interpolate(..., method=name, **options)``)."""
    return {name: method_options(name) for name in METHODS}


def method_options(method: str) -> dict[str, bool]:
    """Option names a method takes, each mapped to whether it is required."""
    family = _family(method)
    parameters = list(inspect.signature(family).parameters.values())[1:]
    return {p.name: p.default is inspect.Parameter.empty for p in parameters}


def _family(method: str) -> Family:
    try:
        return METHODS[method]
    except KeyError:
        import difflib  # on a mistake only

        close = difflib.get_close_matches(str(method), METHODS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise KeyframeError(f"unknown method {method!r}{hint}; valid methods: {', '.join(METHODS)}") from None


def fit(keys: Keyframes, method: str, **options: Any) -> PiecewisePolynomial:
    """Run one family on validated keyframes, checking its options first."""
    family = _family(method)
    accepted = method_options(method)
    unknown = sorted(set(options) - set(accepted))
    if unknown:
        valid = ", ".join(accepted) or "none"
        raise KeyframeError(f"method {method!r} takes no option {unknown[0]!r}; its options: {valid}")
    missing = [name for name, required in accepted.items() if required and name not in options]
    if missing:
        raise KeyframeError(f"method {method!r} needs option {missing[0]!r}")
    return family(keys, **options)


def interpolate(
    times_s: ArrayLike,
    poses_rad: ArrayLike,
    method: str = "natural",
    *,
    period_s: float | None = None,
    periodic: bool = False,
    **options: Any,
) -> PiecewisePolynomial:
    """Fit a curve through keyframes.

    Parameters
    ----------
    times_s : (keyframes,)
        Strictly increasing keyframe times, seconds.
    poses_rad : (keyframes, joints)
        One pose per keyframe, radians (a 1-D array is one joint).
    method : str
        One of :data:`METHODS`: ``linear``, ``hermite``, ``catmull-rom``, ``kochanek-bartels``,
        ``bezier``, ``b-spline``, ``b-spline-interpolating``, ``natural``, ``clamped``,
        ``not-a-knot``, ``quintic``, ``monotone``, ``lagrange``, ``four-point``,
        ``blended-parabolas``.
    periodic : bool, keyword-only
        Close the curve into a loop whose seam is as smooth as every other knot.
    period_s : float, optional, keyword-only
        For a loop: time from the first keyframe until its pose comes round again. Without it
        the last keyframe must repeat the first pose.
    **options
        The method's own options (see each family's docstring); unknown ones are refused.

    Raises
    ------
    KeyframeError
        (a ValueError) for bad keyframes, an unknown method or an option the method does not take.
    """
    _family(method)
    keys = make_keyframes(times_s, poses_rad, periodic, period_s)
    return fit(keys, method, **options)
