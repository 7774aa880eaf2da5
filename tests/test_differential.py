"""Our families against independent implementations: scipy and the ``splines`` package."""

from __future__ import annotations

import numpy as np
import pytest
import splines
from hypothesis import given
from scipy.interpolate import CubicSpline, PchipInterpolator, make_interp_spline

import motionkit as mk
from tests.strategies import Case, cases

TOLERANCE = 1e-9


def dense_times(case: Case) -> np.ndarray:
    times, _ = case.closed()
    inner = np.linspace(times[:-1], times[1:], 9, endpoint=False, axis=1).ravel()
    return np.concatenate([inner, times[-1:]])


def assert_same(ours: mk.PiecewisePolynomial, theirs: object, t: np.ndarray, derivatives: int = 3) -> None:
    for d in range(derivatives):
        expected = theirs(t, d) if d else theirs(t)  # type: ignore[operator]
        scale = max(1.0, float(np.abs(expected).max()))
        assert np.abs(ours(t, d) - expected).max() <= TOLERANCE * scale, f"derivative {d}"


@pytest.mark.parametrize("method", ["natural", "not-a-knot"])
@given(case=cases(periodic=False))
def test_cubic_splines_match_scipy(method: str, case: Case) -> None:
    ours = mk.interpolate(case.times_s, case.poses_rad, method)
    theirs = CubicSpline(case.times_s, case.poses_rad, bc_type=method)
    assert_same(ours, theirs, dense_times(case))


@given(case=cases(periodic=False))
def test_clamped_matches_scipy(case: Case) -> None:
    rng = np.random.default_rng(case.times_s.size)
    start, end = rng.uniform(-1, 1, (2, case.poses_rad.shape[1]))
    ours = mk.interpolate(case.times_s, case.poses_rad, "clamped", end_velocities_rad_s=(start, end))
    theirs = CubicSpline(case.times_s, case.poses_rad, bc_type=((1, start), (1, end)))
    assert_same(ours, theirs, dense_times(case))


@pytest.mark.parametrize("method", ["natural", "clamped", "not-a-knot", "b-spline-interpolating"])
@given(case=cases(min_knots=2, periodic=True))
def test_periodic_cubic_matches_scipy(method: str, case: Case) -> None:
    ours = mk.interpolate(case.times_s, case.poses_rad, method, **case.kwargs)
    theirs = CubicSpline(*case.closed(), bc_type="periodic")
    assert_same(ours, theirs, dense_times(case))


@given(case=cases(periodic=False))
def test_monotone_matches_pchip(case: Case) -> None:
    ours = mk.interpolate(case.times_s, case.poses_rad, "monotone")
    theirs = PchipInterpolator(case.times_s, case.poses_rad)
    assert_same(ours, theirs, dense_times(case), derivatives=2)


@given(case=cases(min_knots=4, periodic=False))
def test_interpolating_b_spline_matches_make_interp_spline(case: Case) -> None:
    ours = mk.interpolate(case.times_s, case.poses_rad, "b-spline-interpolating")
    theirs = make_interp_spline(case.times_s, case.poses_rad, k=3)
    assert_same(ours, theirs, dense_times(case))


def _splines_eval(spline: splines.CubicHermite, t: np.ndarray, d: int) -> np.ndarray:
    return np.asarray(spline.evaluate(t, d))


def _closed_grid(case: Case) -> list[float]:
    return list(case.closed()[0])


@given(case=cases(min_knots=3, max_joints=6))
def test_catmull_rom_matches_splines(case: Case) -> None:
    vertices = list(case.poses_rad)
    if case.periodic:
        theirs = splines.CatmullRom(vertices, grid=_closed_grid(case), endconditions="closed")
    else:
        theirs = splines.CatmullRom(vertices, grid=list(case.times_s))
    ours = mk.interpolate(case.times_s, case.poses_rad, "catmull-rom", **case.kwargs)
    t = dense_times(case)[:-1]
    for d in range(2):
        assert np.abs(ours(t, d) - _splines_eval(theirs, t, d)).max() <= TOLERANCE


@given(case=cases(min_knots=3, max_joints=6))
def test_kochanek_bartels_matches_splines(case: Case) -> None:
    rng = np.random.default_rng(case.times_s.size * 31 + case.poses_rad.shape[1])
    n = case.times_s.size
    tcb = rng.uniform(-0.9, 0.9, (n, 3))
    vertices = list(case.poses_rad)
    if case.periodic:
        theirs = splines.KochanekBartels(vertices, grid=_closed_grid(case), tcb=tcb, endconditions="closed")
    else:
        theirs = splines.KochanekBartels(vertices, grid=list(case.times_s), tcb=tcb[1:-1])
    ours = mk.interpolate(
        case.times_s,
        case.poses_rad,
        "kochanek-bartels",
        tension=tcb[:, 0:1],
        continuity=tcb[:, 1:2],
        bias=tcb[:, 2:3],
        **case.kwargs,
    )
    t = dense_times(case)[:-1]
    assert np.abs(ours(t) - _splines_eval(theirs, t, 0)).max() <= TOLERANCE
