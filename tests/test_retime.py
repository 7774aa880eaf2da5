"""Retiming onto the limits, and arc-length re-parameterisation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

import motionkit as mk
from motionkit.arclength import by_arc_length
from tests.strategies import Case, cases


def limits_for(joints: int, jerk: bool = False) -> mk.JointLimits:
    rng = np.random.default_rng(joints)
    return mk.JointLimits(
        min_rad=np.full(joints, -3.0),
        max_rad=np.full(joints, 3.0),
        max_velocity_rad_s=rng.uniform(1.0, 6.0, joints),
        max_acceleration_rad_s2=rng.uniform(5.0, 40.0, joints),
        max_jerk_rad_s3=rng.uniform(100.0, 900.0, joints) if jerk else None,
    )


@pytest.mark.parametrize("method", ["natural", "quintic", "catmull-rom", "monotone", "not-a-knot"])
@settings(max_examples=25)
@given(case=cases(max_knots=25, max_joints=8, spread=5.0))
def test_fit_to_limits_passes_the_exact_check_between_the_references(method: str, case: Case) -> None:
    limits = limits_for(case.poses_rad.shape[1], jerk=method in {"natural", "quintic", "not-a-knot"})
    try:
        result = mk.fit_to_limits(case.times_s, case.poses_rad, limits, method=method, **case.kwargs)
    except mk.LimitError as err:
        # only a position overshoot may refuse, and it must name the remedy
        assert "monotone" in str(err) and method != "monotone"
        return
    assert mk.check_limits(result.curve, limits).ok
    assert result.report.ok
    assert result.duration_s <= result.uniform_duration_s * (1 + 1e-12)
    assert result.duration_s >= result.lower_bound_s * (1 - 1e-12)
    # the new times are the curve's keyframe times, and the poses still sit on them
    new_times, curve = result
    assert new_times.shape == case.times_s.shape
    assert np.all(np.diff(new_times) > 0)
    assert np.abs(curve(new_times) - case.poses_rad).max() <= 1e-9
    if case.periodic:
        assert result.period_s == pytest.approx(curve.duration_s)


def test_stretching_only_where_needed_beats_uniform_scaling() -> None:
    # one fast sweep among slow moves: uniform scaling slows everything for its sake
    times = np.array([0.0, 1.0, 1.2, 2.2, 3.2])
    poses = np.array([[0.0], [0.2], [1.5], [1.6], [1.5]])
    limits = mk.JointLimits(min_rad=[-3.0], max_rad=[3.0], max_velocity_rad_s=[2.0], max_acceleration_rad_s2=[10.0])
    result = mk.fit_to_limits(times, poses, limits, method="quintic")
    assert result.duration_s < 0.8 * result.uniform_duration_s
    assert result.lower_bound_s <= result.duration_s


def test_an_overshoot_names_monotone_as_the_remedy() -> None:
    times, poses = [0.0, 0.5, 1.0, 1.5], [[0.0], [1.0], [1.0], [0.0]]
    limits = mk.JointLimits(min_rad=[-0.1], max_rad=[1.0], max_velocity_rad_s=[2.0], max_acceleration_rad_s2=[20.0])
    with pytest.raises(mk.LimitError, match="time cannot cure a position overshoot: use method 'monotone'"):
        mk.fit_to_limits(times, poses, limits, method="natural")
    assert mk.fit_to_limits(times, poses, limits, method="monotone").report.ok


def test_a_c0_method_cannot_meet_an_acceleration_limit() -> None:
    limits = mk.JointLimits(min_rad=[-2.0], max_rad=[2.0], max_velocity_rad_s=[2.0], max_acceleration_rad_s2=[20.0])
    with pytest.raises(mk.LimitError, match=r"the velocity steps at t=0\.500 s, so the acceleration is unbounded"):
        mk.fit_to_limits([0.0, 0.5, 1.0], [[0.0], [1.0], [0.0]], limits, method="linear")


def test_options_in_per_second_units_are_retimed_along_the_path_and_zeros_stay_zero() -> None:
    """Given velocities and accelerations cannot be refitted at new times, but the path they
    shape can be retimed: a keyframe at rest stays at rest, the rest scale with the path's speed."""
    limits = mk.JointLimits(min_rad=[-2.0], max_rad=[2.0], max_velocity_rad_s=[2.0], max_acceleration_rad_s2=[20.0])
    times, poses = [0.0, 1.0, 2.0], [[0.0], [1.0], [1.5]]
    result = mk.fit_to_limits(
        times, poses, limits, "quintic", velocities_rad_s=[[0.0], [0.5], [0.0]], accelerations_rad_s2=0.0
    )
    assert result.timing is not None and result.report.ok
    velocity = result.curve(result.times_s, 1)[:, 0]
    assert velocity[0] == 0.0 and abs(velocity[2]) <= 1e-12 and velocity[1] > 0
    assert np.abs(result.curve(result.times_s) - np.array(poses)).max() <= 1e-9


def test_a_slow_motion_is_sped_up_to_its_limits() -> None:
    limits = mk.JointLimits(min_rad=[-2.0], max_rad=[2.0], max_velocity_rad_s=[4.0], max_acceleration_rad_s2=[40.0])
    result = mk.fit_to_limits([0.0, 10.0, 20.0], [[0.0], [1.0], [0.0]], limits, method="clamped")
    assert result.duration_s < 5.0
    ratios = [
        result.report.max_abs_velocity_rad_s[0] / 4.0,
        np.sqrt(result.report.max_abs_acceleration_rad_s2[0] / 40.0),
    ]
    assert max(ratios) == pytest.approx(1.0, abs=1e-6)


@given(case=cases(min_knots=3, max_knots=12, max_joints=3, periodic=True))
def test_by_arc_length_keeps_the_path_at_constant_speed(case: Case) -> None:
    curve = mk.interpolate(case.times_s, case.poses_rad, "natural", **case.kwargs)
    speed = 0.7
    try:
        arc = by_arc_length(curve, speed)
    except mk.KeyframeError as err:
        assert "turns back" in str(err) or "turns sharply" in str(err)
        return
    assert arc.periodic and mk.continuity_report(arc).overall == 2
    t = np.linspace(arc.start_s, arc.end_s, 4001)
    speeds = np.linalg.norm(arc(t, 1), axis=1)
    assert np.abs(speeds / speed - 1).max() < 5e-3
    # same path: each new point lies on the original curve
    original = curve(np.linspace(curve.start_s, curve.end_s, 20001))
    for q in arc(t[::40]):
        assert np.linalg.norm(original - q, axis=1).min() < 2e-3 * (1 + np.abs(original).max())


def test_by_arc_length_refuses_a_path_that_turns_back() -> None:
    curve = mk.interpolate([0.0, 1.0, 2.0], [[0.0], [1.0], [0.0]], "clamped")
    with pytest.raises(mk.KeyframeError, match=r"the path stops and turns back near t=1 s"):
        by_arc_length(curve, 0.5)


def test_by_arc_length_of_a_pan_tilt_scan() -> None:
    # a Lissajous-like scan of two joints never stops, so it has a constant-speed form
    times = np.linspace(0.0, 4.0, 9)[:-1]
    poses = np.stack([0.6 * np.sin(np.pi * times / 2), 0.3 * np.sin(np.pi * times)], axis=1)
    curve = mk.interpolate(times, poses, "natural", periodic=True, period_s=4.0)
    arc = by_arc_length(curve, 0.5, knots_per_segment=32)
    speeds = np.linalg.norm(arc(np.linspace(arc.start_s, arc.end_s, 5000), 1), axis=1)
    assert np.abs(speeds - 0.5).max() < 0.5 * 1e-3
