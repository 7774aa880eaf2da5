"""The exact limit check: never below a sample, exact at its reported time, honest at knots."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

import motionkit as mk
from tests.strategies import Case, cases


def wide_limits(joints: int, jerk: bool = True) -> mk.JointLimits:
    """The widest limits a JointLimits holds."""
    ones = np.ones(joints)
    highest = {key: high * ones for key, (_, high) in mk.limits.LIMIT_RANGES.items()}
    return mk.JointLimits(
        min_rad=-mk.limits.MAX_POSITION_RAD * ones,
        max_rad=mk.limits.MAX_POSITION_RAD * ones,
        max_velocity_rad_s=highest["max_velocity_rad_s"],
        max_acceleration_rad_s2=highest["max_acceleration_rad_s2"],
        max_jerk_rad_s3=highest["max_jerk_rad_s3"] if jerk else None,
    )


def dense(curve: mk.PiecewisePolynomial, per_segment: int = 200) -> np.ndarray:
    b = curve.breakpoints_s
    return np.concatenate([np.linspace(b[:-1], b[1:], per_segment, endpoint=False, axis=1).ravel(), b[-1:]])


@pytest.mark.parametrize("method", ["natural", "quintic", "catmull-rom", "b-spline", "monotone"])
@given(case=cases(max_knots=30, max_joints=8))
def test_extremes_are_never_below_a_dense_sample_and_exact_where_reported(method: str, case: Case) -> None:
    curve = mk.interpolate(case.times_s, case.poses_rad, method, **case.kwargs)
    report = mk.check_limits(curve, wide_limits(curve.joints))
    t = dense(curve)
    values = curve.evaluate(t, (0, 1, 2))
    rows = [
        (values[0].max(axis=0), report.max_position_rad, report.max_position_t_s, 0, 1.0),
        (values[0].min(axis=0), report.min_position_rad, report.min_position_t_s, 0, -1.0),
        (np.abs(values[1]).max(axis=0), report.max_abs_velocity_rad_s, report.max_abs_velocity_t_s, 1, 1.0),
    ]
    if method != "catmull-rom" and method != "monotone":  # C1: acceleration steps are handled below
        rows.append(
            (
                np.abs(values[2]).max(axis=0),
                report.max_abs_acceleration_rad_s2,
                report.max_abs_acceleration_t_s,
                2,
                1.0,
            )
        )
    for sampled, exact, when, d, sign in rows:
        scale = 1e-9 * np.maximum(1.0, np.abs(exact))
        # never below a dense sample (for a minimum: never above)
        assert np.all(sign * (exact - sampled) >= -scale)
        # the value at the reported time is the reported value
        at = np.array([curve(when[j], d)[0, j] for j in range(curve.joints)])
        reported = at if d == 0 else np.abs(at)
        assert np.allclose(reported, exact, rtol=1e-9, atol=1e-12)
        # and a fine local sample around the reported time does no better
        for j in range(curve.joints):
            h = 1e-4 * curve.duration_s
            near = np.clip(when[j] + np.linspace(-h, h, 41), curve.start_s, curve.end_s)
            local = curve(near, d)[:, j]
            best = (sign * local).max() if d == 0 else np.abs(local).max()
            assert best <= sign * exact[j] + scale[j]


def test_a_known_cubic() -> None:
    # q = 3t^2 - 2t^3 on [0, 1]: q' = 6t - 6t^2 peaks at t = 0.5 with 1.5; q'' = 6 - 12t
    coeffs = np.array([0.0, 0.0, 3.0, -2.0])[:, None, None]
    curve = mk.PiecewisePolynomial(np.array([0.0, 1.0]), coeffs)
    limits = mk.JointLimits(
        min_rad=[-1.0],
        max_rad=[1.0],
        max_velocity_rad_s=[1.4],
        max_acceleration_rad_s2=[10.0],
        max_jerk_rad_s3=[10.0],
    )
    report = mk.check_limits(curve, limits)
    assert report.max_abs_velocity_rad_s[0] == pytest.approx(1.5, abs=1e-15)
    assert report.max_abs_velocity_t_s[0] == pytest.approx(0.5, abs=1e-15)
    assert report.max_abs_acceleration_rad_s2[0] == pytest.approx(6.0)
    assert report.max_abs_jerk_rad_s3[0] == pytest.approx(12.0)
    assert report.max_position_rad[0] == pytest.approx(1.0) and report.max_position_t_s[0] == pytest.approx(1.0)
    assert not report.ok
    assert [(v.quantity, round(v.value, 9), v.limit) for v in report.violations] == [
        ("velocity", 1.5, 1.4),
        ("jerk", 12.0, 10.0),
    ]
    assert str(report.violations[0]) == "joint 0: velocity 1.5 rad/s at t=0.5000 s exceeds the limit 1.4"


def test_a_peak_between_samples_is_found() -> None:
    # a 100 Hz sampler misses the overshoot of this sharp segment; the exact check does not
    times = np.array([0.0, 0.015, 0.03])
    poses = np.array([[0.0], [0.59], [0.0]])
    curve = mk.interpolate(times, poses, "natural")
    limits = mk.JointLimits(min_rad=[-2.0], max_rad=[0.58], max_velocity_rad_s=[1e3], max_acceleration_rad_s2=[1e6])
    sampled = curve(np.arange(0, 0.0301, 0.01))[:, 0].max()
    report = mk.check_limits(curve, limits)
    assert sampled < 0.58 < report.max_position_rad[0] == pytest.approx(0.59)
    assert report.violations[0].quantity == "position"


def test_velocity_steps_are_unbounded_accelerations() -> None:
    curve = mk.interpolate([0.0, 1.0, 2.0], [[0.0], [1.0], [0.0]], "linear")
    limits = mk.JointLimits(min_rad=[-1.0], max_rad=[2.0], max_velocity_rad_s=[2.0], max_acceleration_rad_s2=[100.0])
    report = mk.check_limits(curve, limits)
    assert report.max_abs_velocity_rad_s[0] == pytest.approx(1.0)
    assert np.isinf(report.max_abs_acceleration_rad_s2[0])
    assert report.max_abs_acceleration_t_s[0] == pytest.approx(1.0)
    assert [v.quantity for v in report.violations] == ["acceleration"]


def test_acceleration_steps_break_only_a_jerk_limit() -> None:
    times, poses = [0.0, 1.0, 2.0, 3.0], [[0.0], [1.0], [0.0], [0.5]]
    curve = mk.interpolate(times, poses, "catmull-rom")
    base = {
        "min_rad": [-5.0],
        "max_rad": [5.0],
        "max_velocity_rad_s": [10.0],
        "max_acceleration_rad_s2": [100.0],
    }
    assert mk.check_limits(curve, mk.JointLimits(**base)).ok
    with_jerk = mk.check_limits(curve, mk.JointLimits(**base, max_jerk_rad_s3=[1e6]))
    assert [v.quantity for v in with_jerk.violations] == ["jerk"]


def test_limits_are_validated_with_the_joint_named() -> None:
    good = {
        "min_rad": [-1.0, -1.0],
        "max_rad": [1.0, 1.0],
        "max_velocity_rad_s": [1.0, 1.0],
        "max_acceleration_rad_s2": [1.0, 1.0],
    }
    with pytest.raises(ValueError, match=r"min_rad of femur \(2\) is not below max_rad \(1\)"):
        mk.JointLimits(**{**good, "min_rad": [-1.0, 2.0]}, names=("coxa", "femur"))
    with pytest.raises(ValueError, match=r"max_velocity_rad_s of joint 0 is 0; allowed 1e-05..20000"):
        mk.JointLimits(**{**good, "max_velocity_rad_s": [0.0, 1.0]})
    with pytest.raises(ValueError, match=r"max_jerk_rad_s3 of joint 1 is 1e\+300; allowed 1e-05..2e\+08"):
        mk.JointLimits(**{**good, "max_jerk_rad_s3": [1.0, 1e300]})
    with pytest.raises(ValueError, match=r"max_rad of joint 0 is 10000; allowed -2000..2000"):
        mk.JointLimits(**{**good, "max_rad": [1e4, 1.0]})
    with pytest.raises(ValueError, match="max_rad must have one value per joint"):
        mk.JointLimits(**{**good, "max_rad": [1.0]})
    with pytest.raises(ValueError, match="limits must be finite"):
        mk.JointLimits(**{**good, "max_acceleration_rad_s2": [1.0, float("inf")]})
