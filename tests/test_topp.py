"""The time-optimal path retimer: exact, through every keyframe in order, deterministic, and
close to TOPP-RA's optimum of the same path (toppra, a test-only dependency)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import motionkit as mk
from motionkit.topp import compose, path_time, retime_path
from tests.strategies import Case, cases
from tests.test_retime import limits_for


@settings(max_examples=25)
@given(case=cases(max_knots=12, max_joints=6, spread=5.0), method=st.sampled_from(["natural", "clamped", "quintic"]))
def test_the_retimed_path_passes_the_exact_check_through_every_keyframe_in_order(case: Case, method: str) -> None:
    limits = limits_for(case.poses_rad.shape[1], jerk=method != "quintic")
    limits = mk.JointLimits(np.full(limits.joints, -50.0), np.full(limits.joints, 50.0), *_rates(limits))
    curve = mk.interpolate(case.times_s, case.poses_rad, method, **case.kwargs)
    result = retime_path(curve, limits)
    assert result.report.ok and mk.check_limits(result.curve, limits).ok
    at = result.breakpoint_times_s
    assert at.size == curve.segments + 1 and np.all(np.diff(at) > 0)
    assert np.abs(result.curve(at) - curve(curve.breakpoints_s)).max() <= 1e-9  # every keyframe, in order
    again = retime_path(curve, limits)
    assert np.array_equal(again.curve.coeffs, result.curve.coeffs)  # deterministic
    rebuilt = compose(curve, path_time(result.table_t_s, result.table_path_s, curve.periodic), curve.periodic)
    assert np.array_equal(rebuilt.coeffs, result.curve.coeffs)  # what a file's table rebuilds
    if case.periodic:
        assert result.curve.periodic
        report = mk.continuity_report(result.curve)
        assert report.overall == 2  # C2, the seam too
    else:
        start, end = result.curve.evaluate(np.array([result.curve.start_s, result.curve.end_s]), (1,))[0]
        assert np.abs(start).max() <= 1e-9 and np.abs(end).max() <= 1e-9  # from rest to rest


def _rates(limits: mk.JointLimits) -> tuple[object, ...]:
    return (limits.max_velocity_rad_s, limits.max_acceleration_rad_s2, limits.max_jerk_rad_s3)


def workload(seed: int) -> tuple[np.ndarray, np.ndarray, mk.JointLimits]:
    """The issue's workload: 5-11 keyframes, 2-6 joints, velocity and acceleration limits."""
    rng = np.random.default_rng(seed)
    n, joints = int(rng.integers(5, 12)), int(rng.integers(2, 7))
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 1.0, n - 1))])
    poses = rng.uniform(-1.0, 1.0, (n, joints))
    limits = mk.JointLimits(
        np.full(joints, -10.0), np.full(joints, 10.0), rng.uniform(0.5, 2.0, joints), rng.uniform(1.0, 5.0, joints)
    )
    return times, poses, limits


def toppra_duration(times: np.ndarray, poses: np.ndarray, limits: mk.JointLimits) -> float:
    """TOPP-RA's time-optimal duration of the clamped spline path (interpolation scheme, 800 steps)."""
    ta = pytest.importorskip("toppra")
    import toppra.algorithm as algorithm
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    v, a = limits.max_velocity_rad_s, limits.max_acceleration_rad_s2
    path = ta.SplineInterpolator(times, poses, bc_type="clamped")
    problem = algorithm.TOPPRA(
        [
            constraint.JointVelocityConstraint(np.vstack([-v, v]).T),
            constraint.JointAccelerationConstraint(
                np.vstack([-a, a]).T, discretization_scheme=constraint.DiscretizationType.Interpolation
            ),
        ],
        path,
        gridpoints=np.linspace(0.0, times[-1], 801),
        parametrizer="ParametrizeConstAccel",
    )
    return float(problem.compute_trajectory(0, 0).duration)


@pytest.mark.parametrize("seed", range(12))
def test_the_retimed_path_is_within_1_15_of_toppra_on_the_same_clamped_path(seed: int) -> None:
    times, poses, limits = workload(seed)
    optimum = toppra_duration(times, poses, limits)
    result = retime_path(mk.interpolate(times, poses, "clamped"), limits)
    assert result.report.ok
    assert result.curve.duration_s <= 1.15 * optimum, (result.curve.duration_s, optimum)
    assert result.curve.duration_s >= 0.98 * optimum  # not faster than the optimum (its grid aside)
