"""Every family: hits its keyframes, reaches its continuity class, closes loops seamlessly."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

import motionkit as mk
from motionkit.families.basis import CATMULL_ROM, UNIFORM_BSPLINE, from_basis
from motionkit.families.polynomial import LAGRANGE_MAX_KEYFRAMES
from tests.strategies import Case, cases

# The class each family guarantees at every knot (and a loop's seam).
GUARANTEED = {
    "linear": 0,
    "hermite": 1,
    "catmull-rom": 1,
    "kochanek-bartels": 1,  # with continuity = 0
    "bezier": 1,  # automatic handles
    "b-spline": 2,
    "b-spline-interpolating": 2,
    "natural": 2,
    "clamped": 2,
    "not-a-knot": 2,
    "quintic": 2,
    "monotone": 1,
    "lagrange": 2,
    "four-point": 0,
    "blended-parabolas": 1,
}
LOOPS = sorted(set(mk.methods()) - {"lagrange"})


def options_for(method: str, case: Case, rng: np.random.Generator) -> dict[str, object]:
    n = case.times_s.size
    joints = case.poses_rad.shape[1]
    if method == "hermite":
        return {"velocities_rad_s": rng.uniform(-2, 2, (n, joints))}
    if method == "kochanek-bartels":
        return {"tension": rng.uniform(-0.9, 0.9, (n, 1)), "bias": rng.uniform(-0.9, 0.9, (n, 1))}
    if method == "catmull-rom":
        return {"tension": float(rng.uniform(-0.5, 0.9))}
    return {}


def fit(method: str, case: Case, seed: int = 0) -> mk.PiecewisePolynomial:
    rng = np.random.default_rng(seed)
    return mk.interpolate(case.times_s, case.poses_rad, method=method, **case.kwargs, **options_for(method, case, rng))


def test_method_table_is_complete() -> None:
    assert set(GUARANTEED) == set(mk.methods())
    assert set(mk.methods()) - {"b-spline"} == mk.INTERPOLATING


@pytest.mark.parametrize("method", sorted(mk.INTERPOLATING - {"lagrange"}))
@given(case=cases())
def test_interpolating_methods_hit_every_keyframe(method: str, case: Case) -> None:
    curve = fit(method, case)
    times, poses = case.closed()
    assert np.abs(curve(times) - poses).max() <= 1e-9


@given(case=cases(max_knots=LAGRANGE_MAX_KEYFRAMES, periodic=False))
def test_lagrange_hits_every_keyframe(case: Case) -> None:
    curve = fit("lagrange", case)
    assert np.abs(curve(case.times_s) - case.poses_rad).max() <= 1e-9


def _assert_guaranteed_class(method: str, case: Case) -> None:
    report = mk.continuity_report(fit(method, case))
    expected_knots = case.times_s.size - (0 if case.periodic else 2)
    assert report.knots_s.size == expected_knots
    assert np.all(report.classes >= GUARANTEED[method]), report.jumps


@pytest.mark.parametrize("method", sorted(set(mk.methods()) - {"lagrange"}))
@given(case=cases())
def test_guaranteed_class_holds_at_every_knot_and_seam(method: str, case: Case) -> None:
    _assert_guaranteed_class(method, case)


@given(case=cases(max_knots=LAGRANGE_MAX_KEYFRAMES, periodic=False))
def test_lagrange_is_smooth_at_every_knot(case: Case) -> None:
    _assert_guaranteed_class("lagrange", case)


@pytest.mark.parametrize("method", LOOPS)
@given(case=cases(periodic=True))
def test_loops_are_seamless(method: str, case: Case) -> None:
    curve = fit(method, case)
    report = mk.continuity_report(curve)
    assert report.periodic and curve.periodic
    seam = report.classes[-1]
    assert np.all(seam >= GUARANTEED[method])
    # one period later the curve is where it was, derivatives included: at the middle of every
    # segment (at a knot a C1 curve's acceleration has two values, and which one a time one
    # period on lands on is a matter of rounding)
    b = curve.breakpoints_s
    t = (b[:-1] + b[1:]) / 2
    for d in range(3):
        here, later = curve(t, d), curve(t + curve.duration_s, d)
        scale = max(1.0, float(np.abs(here).max()))  # rounding is relative to the curve's own size
        assert np.allclose(here, later, rtol=1e-9, atol=1e-9 * scale)


# Generic random data: methods below C2 are measured at their true class, not above it.
TRUE_CLASS = {m: c for m, c in GUARANTEED.items() if c < 2}


@pytest.mark.parametrize("method", sorted(TRUE_CLASS))
@pytest.mark.parametrize("periodic", [False, True])
def test_methods_below_c2_are_measured_at_their_true_class(method: str, periodic: bool) -> None:
    rng = np.random.default_rng(7)
    times = np.cumsum(rng.uniform(0.2, 1.0, 9))
    poses = rng.normal(size=(9, 3))
    case = Case(times, poses, periodic, float(times[-1] - times[0] + 0.5) if periodic else None)
    report = mk.continuity_report(fit(method, case, seed=3))
    assert report.overall == TRUE_CLASS[method]
    classes = report.knot_classes
    if method == "four-point" and not periodic:
        # the first two (and last two) segments share the cubic through the end keyframes
        assert classes[0] == classes[-1] == 2
        classes = classes[1:-1]
    assert np.all(classes == TRUE_CLASS[method])


def test_kochanek_bartels_with_continuity_reports_c0_only_where_it_is_set() -> None:
    times = np.array([0.0, 0.5, 1.2, 1.6, 2.5])
    poses = np.array([[0.0, 1.0], [0.4, 0.2], [0.1, -0.3], [0.7, 0.5], [0.2, 0.0]])
    curve = mk.interpolate(times, poses, "kochanek-bartels", continuity=[0, 0, 0.6, 0, 0])
    report = mk.continuity_report(curve)
    assert report.knot_classes.tolist() == [1, 0, 1]
    assert report.label(1) == "C0"
    assert report.jumps[1, 1].max() > 0.1


def test_g1_is_reported_where_only_the_tangent_length_changes() -> None:
    # Bezier handles collinear with the keyframe but at different distances: G1, not C1.
    times = np.array([0.0, 1.0, 2.0])
    poses = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    handles = np.array([[[0.2, 0.5], [0.8, 0.9]], [[1.4, 1.2], [1.8, 0.5]]])
    curve = mk.interpolate(times, poses, "bezier", handles_rad=handles)
    report = mk.continuity_report(curve)
    assert report.label(0) == "G1"
    assert report.label() == "G1"


def test_uniform_catmull_rom_is_the_lecture_basis_matrix() -> None:
    rng = np.random.default_rng(1)
    poses = rng.normal(size=(8, 3))
    curve = mk.interpolate(np.arange(8.0), poses, "catmull-rom", periodic=True, period_s=8.0)
    neighbours = (np.arange(8)[:, None] + np.arange(-1, 3)) % 8
    lecture = from_basis(np.arange(9.0), CATMULL_ROM, poses[neighbours], periodic=True)
    assert np.abs(curve.coeffs - lecture.coeffs).max() < 1e-12


def test_uniform_b_spline_is_the_lecture_basis_matrix() -> None:
    rng = np.random.default_rng(2)
    poses = rng.normal(size=(7, 2))
    curve = mk.interpolate(np.arange(7.0) * 0.5, poses, "b-spline", periodic=True, period_s=3.5)
    neighbours = (np.arange(7)[:, None] + np.arange(-1, 3)) % 7
    lecture = from_basis(np.arange(8.0) * 0.5, UNIFORM_BSPLINE, poses[neighbours], periodic=True)
    assert np.abs(curve.coeffs - lecture.coeffs).max() < 1e-12


@given(case=cases(min_knots=4, periodic=False))
def test_open_b_spline_starts_and_ends_on_the_end_keyframes(case: Case) -> None:
    curve = fit("b-spline", case)
    ends = curve(case.times_s[[0, -1]])
    assert np.abs(ends - case.poses_rad[[0, -1]]).max() <= 1e-9


@given(case=cases(min_knots=4, periodic=False))
def test_blended_parabolas_share_catmull_rom_interior_segments(case: Case) -> None:
    blended = mk.interpolate(case.times_s, case.poses_rad, "blended-parabolas")
    cr = mk.interpolate(case.times_s, case.poses_rad, "catmull-rom")
    inner = slice(1, -1)
    scale = 1.0 + np.abs(cr.coeffs[:, inner]).max()
    assert np.abs(blended.coeffs[:, inner] - cr.coeffs[:, inner]).max() <= 1e-9 * scale


def _stays_between_keyframes(curve: mk.PiecewisePolynomial, times: np.ndarray, poses: np.ndarray) -> None:
    for i in range(times.size - 1):
        t = np.linspace(times[i], times[i + 1], 101)
        q = curve(t)
        lo = np.minimum(poses[i], poses[i + 1]) - 1e-12
        hi = np.maximum(poses[i], poses[i + 1]) + 1e-12
        assert np.all(q >= lo) and np.all(q <= hi), f"segment {i} leaves its keyframes' range"


@given(case=cases(max_knots=30))
def test_monotone_never_overshoots(case: Case) -> None:
    _stays_between_keyframes(fit("monotone", case), *case.closed())


@given(case=cases(max_knots=30))
def test_clamped_bezier_handles_never_overshoot(case: Case) -> None:
    curve = mk.interpolate(case.times_s, case.poses_rad, "bezier", clamp_overshoot=True, **case.kwargs)
    _stays_between_keyframes(curve, *case.closed())
    assert np.all(mk.continuity_report(curve).classes >= 1)


def test_quintic_between_rest_poses_is_minimum_jerk() -> None:
    times = np.array([0.0, 2.0, 3.0])
    poses = np.array([[0.0], [1.0], [-0.5]])
    curve = mk.interpolate(times, poses, "quintic", velocities_rad_s=0.0, accelerations_rad_s2=0.0)
    s = np.linspace(0, 1, 11)
    expected = 10 * s**3 - 15 * s**4 + 6 * s**5
    assert np.allclose(curve(2.0 * s)[:, 0], expected, atol=1e-12)
    assert np.allclose(curve(2.0 + s)[:, 0], 1.0 - 1.5 * expected, atol=1e-12)


def test_hermite_takes_the_given_velocities() -> None:
    times = np.array([0.0, 1.0, 3.0])
    poses = np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5]])
    velocities = np.array([[0.1, -0.2], [0.5, 0.0], [-1.0, 2.0]])
    curve = mk.interpolate(times, poses, "hermite", velocities_rad_s=velocities)
    assert np.allclose(curve(times, 1), velocities, atol=1e-12)


def test_clamped_takes_the_given_end_velocities() -> None:
    times = np.array([0.0, 1.0, 1.5, 3.0])
    poses = np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5], [0.0, 0.2]])
    curve = mk.interpolate(times, poses, "clamped", end_velocities_rad_s=([0.3, -0.1], 0.0))
    assert np.allclose(curve(times[[0, -1]], 1), [[0.3, -0.1], [0.0, 0.0]], atol=1e-12)


def test_lagrange_is_one_polynomial() -> None:
    times = np.array([0.0, 0.3, 1.0, 1.4, 2.0])
    poses = (times**4 - 2 * times**2 + 0.5)[:, None]
    curve = mk.interpolate(times, poses, "lagrange")
    t = np.linspace(0, 2, 41)
    assert np.allclose(curve(t)[:, 0], t**4 - 2 * t**2 + 0.5, atol=1e-12)


def test_four_point_uses_the_cubic_through_four_neighbours() -> None:
    times = np.array([0.0, 1.0, 2.5, 3.0, 4.0, 6.0])
    poses = (0.1 * times**3 - times)[:, None]  # a cubic: every four-point cubic is this one
    curve = mk.interpolate(times, poses, "four-point")
    t = np.linspace(0, 6, 61)
    assert np.allclose(curve(t)[:, 0], 0.1 * t**3 - t, atol=1e-12)
    assert mk.continuity_report(curve).overall == 2  # so here it is smooth


def test_a_lagrange_polynomial_that_swings_far_between_keyframes_is_still_smooth_at_them() -> None:
    """Twelve unevenly spaced keyframes (found by hypothesis): the polynomial reaches 1e5 rad
    between them, so evaluating a segment's end rounds by 2e-9 rad, more than the relative
    tolerance of the knots' own values; the report called it a position jump (and the exact
    check an infinite velocity). Rounding is judged against the size of the terms evaluated."""
    times = [0.0, 1.07004092, 2.14937824, 2.6053883, 2.83737845, 2.95458829, 3.26378462, 3.59670209]
    times += [3.71096251, 3.82640059, 5.72179701, 6.40448042]
    poses = np.random.default_rng(97).uniform(-1.5, 1.5, (12, 3))  # a jump 1.8 x the old tolerance
    curve = mk.interpolate(times, poses, "lagrange")
    assert np.abs(curve(np.linspace(0.0, 6.4, 2001))).max() > 1e4  # it does swing
    report = mk.continuity_report(curve)
    assert report.label() == "C2" and not report.steps.any()
    step = mk.interpolate(times, poses, "linear")  # a real step in velocity still is one
    assert mk.continuity_report(step).label() == "C0" and mk.continuity_report(step).steps[:, 1].any()
