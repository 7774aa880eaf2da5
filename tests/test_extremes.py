"""The library at the ends of the floats: every public function given numbers from 5e-324 to
1e300 (and their negatives) answers or raises an InputError naming the argument or a
LimitError naming the limit; no other exception, and no numpy warning (pytest makes a
RuntimeWarning an error), escapes."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import motionkit as mk
from motionkit.arclength import by_arc_length
from motionkit.numbers import float_array

# magnitudes across the whole float range, dense at the ends where the defects were
MAGNITUDES = st.one_of(
    st.sampled_from([5e-324, 1e-320, 1e-300, 1e-100, 1e-12, 1e-6, 1.0, 1e6, 1e12, 1e100, 1e300, 1.7e308]),
    st.floats(min_value=5e-324, max_value=1.7e308, allow_nan=False, allow_infinity=False),
)
SIGNED = st.one_of(MAGNITUDES, MAGNITUDES.map(lambda x: -x), st.just(0.0))
ANSWERS = (mk.InputError, mk.LimitError)

TIMES = [0.0, 1.0, 2.0, 3.0]
POSES = np.array([[0.0, 0.1], [0.5, -0.2], [0.2, 0.3], [0.0, 0.1]])
CURVE = mk.interpolate(TIMES, POSES, "natural")
LOOP = mk.interpolate(TIMES, np.vstack([POSES[:3], POSES[:1]]), "natural", periodic=True)
SLOW = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def limits(v: float = 2.0, a: float = 10.0, j: float | None = None, p: float = 3.0) -> mk.JointLimits:
    return mk.JointLimits(
        min_rad=np.full(2, -p),
        max_rad=np.full(2, p),
        max_velocity_rad_s=np.full(2, v),
        max_acceleration_rad_s2=np.full(2, a),
        max_jerk_rad_s3=None if j is None else np.full(2, j),
    )


def answers(call: Callable[[], Any], *names: str) -> None:
    """``call`` returns, or raises one of ANSWERS whose message names one of ``names``."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's, and any other
        try:
            call()
        except ANSWERS as err:
            assert any(name in str(err) for name in names), err


@SLOW
@given(value=MAGNITUDES, which=st.sampled_from(["v", "a", "j"]))
def test_fit_to_limits_at_any_limit(value: float, which: str) -> None:
    def fit() -> None:
        result = mk.fit_to_limits(TIMES, POSES, limits(**{which: value}))
        assert mk.check_limits(result.curve, limits(**{which: value})).ok

    answers(fit, "max_velocity_rad_s", "max_acceleration_rad_s2", "max_jerk_rad_s3", "limit")


@SLOW
@given(factor=SIGNED)
def test_time_scaling_by_any_factor_and_checking_the_result(factor: float) -> None:
    def scale_and_check() -> None:
        curve = CURVE.time_scaled(factor)
        mk.check_limits(curve, limits(v=2e4, a=2e6, j=2e8))

    answers(scale_and_check, "time scale factor", "segment")


@SLOW
@given(speed=SIGNED)
def test_by_arc_length_at_any_speed(speed: float) -> None:
    answers(lambda: by_arc_length(CURVE, speed), "speed_rad_s")


@SLOW
@given(period=SIGNED, scale=MAGNITUDES)
def test_interpolate_at_any_period_and_size(period: float, scale: float) -> None:
    with np.errstate(over="ignore"):  # the inputs may be inf: that is the point
        big_poses, big_times = POSES * scale, np.array(TIMES) * scale
    answers(lambda: mk.interpolate(TIMES, big_poses, "natural"), "poses", "pose", "times")
    answers(lambda: mk.interpolate(big_times, POSES, "natural"), "times", "t_s", "keyframe")
    answers(
        lambda: mk.interpolate(TIMES, np.vstack([POSES[:3], POSES[:1]]), "natural", periodic=True, period_s=period),
        "period_s",
    )


@SLOW
@given(rate=SIGNED)
def test_sampling_and_streaming_at_any_rate(rate: float) -> None:
    answers(lambda: mk.sample(CURVE, rate), "rate_hz", "sampling")
    answers(lambda: next(iter(mk.stream(LOOP, rate, loops=None))), "rate_hz")


@SLOW
@given(value=SIGNED, which=st.sampled_from(["min_rad", "max_rad", "v", "a", "j"]))
def test_a_move_within_any_limits(value: float, which: str) -> None:
    def move() -> None:
        if which in ("min_rad", "max_rad"):
            lo, hi = (value, 3.0) if which == "min_rad" else (-3.0, value)
            lim = mk.JointLimits(np.full(2, lo), np.full(2, hi), np.full(2, 2.0), np.full(2, 10.0))
        else:
            lim = limits(**{which: value})
        mk.MoveGenerator(lim).move(mk.JointState.at_rest([0.0, 0.0]), mk.JointState.at_rest([1.0, -1.0]))

    answers(move, "min_rad", "max_rad", "max_velocity", "max_acceleration", "max_jerk", "limits", "joint")


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: float_array([10**400], "poses_rad"), "poses_rad"),
        (lambda: mk.interpolate(TIMES, [[10**400, 0]] * 4, "natural"), "poses_rad"),
        (lambda: mk.interpolate(TIMES, POSES[:, :1], "natural", periodic=True, period_s="x"), "period_s"),
        (lambda: mk.interpolate(TIMES, POSES[:, :1], "natural", periodic=True, period_s=10**400), "period_s"),
        (lambda: mk.sample(LOOP, 50.0, loops=None), "loops"),
        (lambda: mk.sample(LOOP, 50.0, loops=2.5), "loops"),
        (lambda: mk.sample(LOOP, 50.0, loops="2"), "loops"),
        (lambda: mk.MoveGenerator(limits(), jerk_time_s=1e-300), "jerk_time_s"),
        (lambda: by_arc_length(CURVE, 1.0, knots_per_segment=10**9), "knots_per_segment"),
        (lambda: by_arc_length(CURVE, 1.0, tolerance=float("nan")), "tolerance"),
    ],
)
def test_what_a_float_cannot_hold_is_an_input_error_naming_the_argument(call: Callable[[], Any], name: str) -> None:
    with pytest.raises(mk.InputError, match=name):
        call()


def test_a_curve_built_by_hand_beyond_the_floats_is_refused_by_the_check() -> None:
    # a 1e300 s segment: its cubic term's scale is beyond any float
    coeffs = np.zeros((4, 1, 1))
    coeffs[1:, 0, 0] = [1e-300, 1e-300, 1e-300]
    curve = mk.PiecewisePolynomial(np.array([0.0, 1e300]), coeffs)
    one = mk.JointLimits(np.array([-1.0]), np.array([1.0]), np.array([1.0]), np.array([1.0]))
    with pytest.raises(mk.InputError, match=r"segment 0 of the curve \(1e\+300 s long\) reaches values beyond"):
        mk.check_limits(curve, one)
