"""PiecewisePolynomial: evaluation, derivatives, wrapping, scaling, validation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

import motionkit as mk
from motionkit.errors import InputError
from tests.paths import PROFILES
from tests.strategies import Case, cases


def simple() -> mk.PiecewisePolynomial:
    # q(t) = t^3 on [0, 1), then 1 + 3u + 3u^2 + u^3 = (1 + u)^3 on [1, 2]: one cubic, two segments
    coeffs = np.zeros((4, 2, 1))
    coeffs[3, 0, 0] = 1.0
    coeffs[:, 1, 0] = [1.0, 3.0, 3.0, 1.0]
    return mk.PiecewisePolynomial(np.array([0.0, 1.0, 2.0]), coeffs)


def test_evaluates_positions_and_derivatives_exactly() -> None:
    curve = simple()
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    assert np.allclose(curve(t)[:, 0], t**3)
    assert np.allclose(curve(t, 1)[:, 0], 3 * t**2)
    assert np.allclose(curve(t, 2)[:, 0], 6 * t)
    assert np.allclose(curve(t, 3)[:, 0], 6.0)
    assert np.allclose(curve(t, 4)[:, 0], 0.0)
    assert curve(0.5).shape == (1, 1)
    assert curve.evaluate(t, (0, 2)).shape == (2, 5, 1)


def test_derivative_curve_equals_evaluated_derivative() -> None:
    curve = simple()
    t = np.linspace(0, 2, 17)
    assert np.allclose(curve.derivative()(t), curve(t, 1))
    assert np.allclose(curve.derivative(2)(t), curve(t, 2))
    assert curve.derivative(5).order == 0


@given(case=cases(max_knots=20))
def test_grouped_and_scattered_evaluation_agree(case: Case) -> None:
    curve = mk.interpolate(case.times_s, case.poses_rad, "natural", **case.kwargs)
    rng = np.random.default_rng(0)
    t = np.sort(rng.uniform(curve.start_s, curve.end_s, 5000))  # long runs per segment
    shuffled = rng.permutation(t.size)  # one run per sample
    assert np.allclose(curve(t)[shuffled], curve(t[shuffled]), rtol=0, atol=1e-12)


def test_periodic_curves_wrap_time_and_open_ones_refuse_outside() -> None:
    times = np.array([0.0, 1.0, 2.0])
    poses = np.array([[0.0], [1.0], [0.5]])
    loop = mk.interpolate(times, poses, "natural", periodic=True, period_s=3.0)
    assert loop.period_s == pytest.approx(3.0)
    assert np.allclose(loop([0.4, 1.7]), loop([3.4, -1.3]))
    open_curve = mk.interpolate(times, poses, "natural")
    with pytest.raises(ValueError, match=r"t_s=2.5 is outside the curve's span \[0, 2\] s"):
        open_curve(2.5)


def test_time_scaling_follows_the_chain_rule() -> None:
    curve = mk.interpolate([0.0, 1.0, 2.5, 3.0], [[0.0], [1.0], [-0.5], [0.2]], "natural")
    slow = curve.time_scaled(2.0)
    t = np.linspace(0, 3, 13)
    assert slow.duration_s == pytest.approx(6.0)
    for d in range(4):
        assert np.allclose(slow(2.0 * t, d), curve(t, d) / 2.0**d)
    with pytest.raises(ValueError, match="factor must be finite and > 0"):
        curve.time_scaled(0.0)


@pytest.mark.parametrize(
    ("breaks", "coeffs", "message"),
    [
        ([0.0], np.zeros((2, 0, 1)), "at least 2 entries"),
        ([0.0, 1.0], np.zeros((2, 2, 1)), r"coeffs must have shape \(order\+1, 1, joints\)"),
        ([0.0, 0.0], np.zeros((2, 1, 1)), r"breakpoint 1 \(0\) is not after breakpoint 0 \(0\)"),
        ([0.0, 1.0], np.full((2, 1, 1), np.nan), "must be finite"),
    ],
)
def test_malformed_curves_are_refused(breaks: list[float], coeffs: np.ndarray, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        mk.PiecewisePolynomial(np.array(breaks), coeffs)


def test_curves_are_immutable() -> None:
    curve = simple()
    with pytest.raises(ValueError, match="read-only"):
        curve.coeffs[0, 0, 0] = 1.0


@given(case=cases(max_knots=12))
def test_a_reversed_curve_is_the_same_path_backwards_and_twice_is_the_curve(case: Case) -> None:
    curve = mk.interpolate(case.times_s, case.poses_rad, "quintic", **case.kwargs)
    back = curve.reversed()
    assert back.start_s == curve.start_s and back.end_s == curve.end_s
    t = np.random.default_rng(2).uniform(curve.start_s, curve.end_s, 200)
    mirrored = curve.start_s + curve.end_s - t
    scale = 1.0 + np.abs(curve.evaluate(t, (0, 1, 2, 3))).max()
    signs = np.array([1.0, -1.0, 1.0, -1.0])[:, None, None]  # odd derivatives change sign
    expected = signs * curve.evaluate(mirrored, (0, 1, 2, 3))
    assert np.allclose(back.evaluate(t, (0, 1, 2, 3)), expected, rtol=0, atol=1e-9 * scale)
    again = back.reversed()
    assert np.allclose(again.evaluate(t, (0, 1, 2)), curve.evaluate(t, (0, 1, 2)), rtol=0, atol=1e-9 * scale)


@given(case=cases(max_knots=12))
def test_a_refined_curve_is_the_same_function_with_more_breakpoints(case: Case) -> None:
    curve = mk.interpolate(case.times_s, case.poses_rad, "quintic", **case.kwargs)
    rng = np.random.default_rng(1)
    cuts = rng.uniform(curve.start_s - 1.0, curve.end_s + 1.0, 25)  # some outside the span: ignored
    finer = curve.refined(np.concatenate([cuts, curve.breakpoints_s[1:2]]))  # a knot again: not doubled
    inside = cuts[(cuts > curve.start_s) & (cuts < curve.end_s)]
    assert finer.segments == curve.segments + np.unique(inside).size
    assert finer.periodic == curve.periodic and finer.order == curve.order
    assert set(curve.breakpoints_s) <= set(finer.breakpoints_s)
    t = np.concatenate([rng.uniform(curve.start_s, curve.end_s, 400), finer.breakpoints_s])
    scale = 1.0 + np.abs(curve.evaluate(t, (0, 1, 2, 3))).max()
    assert np.allclose(finer.evaluate(t, (0, 1, 2, 3)), curve.evaluate(t, (0, 1, 2, 3)), rtol=0, atol=1e-9 * scale)
    assert curve.refined([curve.start_s, curve.end_s]) is curve  # nothing inside: the curve itself


def test_one_time_is_evaluated_as_the_array_path_evaluates_it_to_the_last_bit() -> None:
    """A loop's cycle asks one time at a time: that path (bisect, one product a derivative) gives
    exactly what the array path gives, at knots and at the span's ends too, and refuses alike."""
    for name in ("hexapod/tripod.toml", "hexapod/stand-up.toml", "pan-tilt/scan.toml"):
        curve = mk.load_motion(PROFILES / name).curve()
        rng = np.random.default_rng(7)
        span = (curve.start_s - 3.0, curve.end_s + 3.0) if curve.periodic else (curve.start_s, curve.end_s)
        times = np.concatenate([rng.uniform(*span, 500), curve.breakpoints_s])
        for t in times:
            for derivatives in ((0, 1, 2), (3, 0), (curve.order + 1,)):
                assert np.array_equal(curve.evaluate(float(t), derivatives), curve.evaluate([t], derivatives))
        if not curve.periodic:
            with pytest.raises(InputError, match="outside the curve's span"):
                curve.evaluate(curve.end_s + 1.0)
        with pytest.raises(InputError, match="t_s must be finite"):
            curve.evaluate(float("nan"))


@given(case=cases(max_knots=20))
def test_the_state_at_one_time_is_the_evaluation_there(case: Case) -> None:
    """``state_at`` (a loop's cycle: p, v and a in one product) agrees with ``evaluate``; an open
    curve's time is clamped to its span."""
    curve = mk.interpolate(case.times_s, case.poses_rad, "quintic", **case.kwargs)
    inside = np.linspace(curve.start_s, curve.end_s, 23)
    for t in inside:
        np.testing.assert_allclose(curve.state_at(float(t)), curve.evaluate(float(t))[:, 0, :], rtol=1e-12, atol=1e-9)
    if not curve.periodic:
        np.testing.assert_allclose(curve.state_at(curve.end_s + 1.0), curve.evaluate(curve.end_s)[:, 0, :], atol=1e-9)
        np.testing.assert_allclose(
            curve.state_at(curve.start_s - 1.0), curve.evaluate(curve.start_s)[:, 0, :], atol=1e-9
        )
