"""Composition as algebra on the curve form: exact results, checked exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import motionkit as mk
from motionkit import compose as cp
from motionkit.continuity import continuity_report
from motionkit.curve import JointCurve, PiecewisePolynomial
from motionkit.limits import JointLimits, check_limits
from tests.clirun import invoke
from tests.paths import ROOT

TRIPOD = ROOT / "profiles" / "hexapod" / "tripod.toml"
SCAN = ROOT / "profiles" / "pan-tilt" / "scan.toml"


def dense(curve: PiecewisePolynomial, derivative: int = 0, n: int = 4001) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(curve.start_s, curve.end_s, n)
    return t, curve(t, derivative)


def limits_of(names: tuple[str, ...], velocity: float, acceleration: float) -> JointLimits:
    n = len(names)
    return JointLimits([-10.0] * n, [10.0] * n, [velocity] * n, [acceleration] * n, names=names)


def motion(seed: int, joints: tuple[str, ...] = ("a", "b", "c"), loop: bool = False) -> JointCurve:
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.2, 1.0, 6))
    times -= times[0]
    poses = rng.uniform(-1.0, 1.0, (6, len(joints)))
    if loop:
        return JointCurve(mk.interpolate(times[:-1], poses[:-1], "natural", periodic=True, period_s=times[-1]), joints)
    return JointCurve(mk.interpolate(times, poses, "quintic"), joints)


def test_mirror_twice_is_the_motion_itself_and_once_swaps_with_signs() -> None:
    m = motion(1, ("l_hip", "r_hip", "waist"))
    mirroring = cp.MirrorMap(
        partner={"l_hip": "r_hip", "r_hip": "l_hip", "waist": "waist"},
        flips={"l_hip": True, "r_hip": True, "waist": True},
    )
    once, twice = cp.mirror(m, mirroring), cp.mirror(cp.mirror(m, mirroring), mirroring)
    assert np.array_equal(twice.curve.coeffs, m.curve.coeffs) and twice.joints == m.joints
    t, q = dense(m.curve)
    mirrored = once.curve(t)
    assert np.array_equal(mirrored[:, 0], -q[:, 1]) and np.array_equal(mirrored[:, 2], -q[:, 2])


def test_mirror_refuses_a_joint_without_its_counterpart() -> None:
    mirroring = cp.MirrorMap(partner={"l_hip": "r_hip", "r_hip": "l_hip"}, flips={"l_hip": False, "r_hip": False})
    with pytest.raises(mk.InputError, match=r"drives 'l_hip' but not their counterparts \('r_hip'\)"):
        cp.mirror(JointCurve(motion(2, ("l_hip",)).curve, ("l_hip",)), mirroring)


@given(st.integers(0, 2**32 - 1))
def test_a_zero_layer_changes_nothing(seed: int) -> None:
    base, layer = motion(seed), motion(seed + 1, ("b", "c"))
    for composed in (
        cp.add(base, layer, weight=0.0),
        cp.override(base, layer, weight=0.0, fade_in_s=0.3, fade_out_s=0.3),
        cp.add(base, cp.oscillator(("a",), 0.0, 1.0)),
    ):
        t, q = dense(base.curve)
        assert np.allclose(composed.curve(t), q, atol=1e-12, rtol=0)


@given(st.integers(0, 2**32 - 1), st.floats(0.1, 0.9), st.sampled_from(["minjerk", "linear", "ease-in-out"]))
def test_a_crossfade_is_c2_at_both_seams_and_the_motions_outside_the_overlap(
    seed: int, share: float, ease: str
) -> None:
    a, b = motion(seed), motion(seed + 7)
    overlap = share * min(a.curve.duration_s, b.curve.duration_s)
    faded = cp.crossfade(a, b, overlap, ease)
    start = a.curve.end_s - overlap
    assert faded.curve.end_s == pytest.approx(start + b.curve.duration_s)
    assert continuity_report(faded.curve).overall == 2  # C2 everywhere, the seams included
    before = np.linspace(a.curve.start_s, start, 200)
    after = np.linspace(a.curve.end_s, faded.curve.end_s, 200)
    assert np.allclose(faded.curve(before), a.curve(before), atol=1e-9)
    assert np.allclose(faded.curve(after), b.curve(after - start), atol=1e-9)


@given(st.integers(0, 2**32 - 1))
def test_the_exact_check_of_a_composition_agrees_with_a_dense_sampled_one(seed: int) -> None:
    base = motion(seed, loop=True)
    layers = [
        cp.Layer(cp.oscillator(("a", "b"), 0.2, base.curve.duration_s / 2), "add"),
        cp.Layer(cp.noise(("c",), 0.1, base.curve.duration_s / 6, base.curve.duration_s, seed=seed), "add"),
    ]
    composed = cp.compose(base, layers)
    assert composed.curve.periodic
    report = check_limits(composed.curve, limits_of(("a", "b", "c"), 100.0, 1000.0))
    for derivative, peak in ((1, report.max_abs_velocity_rad_s), (2, report.max_abs_acceleration_rad_s2)):
        _, sampled = dense(composed.curve, derivative, 20001)
        top = np.abs(sampled).max(axis=0)
        assert np.all(top <= peak + 1e-9) and np.allclose(top, peak, rtol=1e-3)


def test_an_oscillator_is_within_its_stated_bound_of_the_sine_and_c2() -> None:
    for tolerance in (1e-3, 1e-6, 1e-9):
        osc = cp.oscillator(("x", "y"), [0.5, 1.2], 2.0, [0.0, 1.0], tolerance_rad=tolerance)
        t = np.linspace(0.0, 4.0, 40001)  # two periods: the seam too
        exact = np.array([0.5, 1.2]) * np.sin(math.pi * t[:, None] + np.array([0.0, 1.0]))
        assert np.abs(osc.curve(t) - exact).max() <= tolerance
        assert osc.curve.periodic and continuity_report(osc.curve).overall == 2
    # (2 pi / 11)^6 / 46080 = 7.5e-7 <= 1e-6 < 1.3e-6 = (2 pi / 10)^6 / 46080
    assert cp.oscillator_segments(1e-6) == 11


def test_noise_is_seeded_a_c2_loop_and_within_reach_of_its_amplitude() -> None:
    one, again, other = (cp.noise(("x",), 0.1, 0.5, 4.0, seed=s) for s in (3, 3, 4))
    assert np.array_equal(one.curve.coeffs, again.curve.coeffs) and not np.array_equal(
        one.curve.coeffs, other.curve.coeffs
    )
    assert one.curve.periodic and one.curve.duration_s == pytest.approx(4.0)
    assert continuity_report(one.curve).overall == 2
    _, q = dense(one.curve)
    assert np.abs(q).max() <= 0.2  # keys within 0.1; the spline swings a little past them


def test_slices_concatenated_give_the_motion_back() -> None:
    m = motion(5)
    cut = 0.37 * m.curve.duration_s
    whole = cp.concat(cp.slice(m, 0.0, cut), cp.slice(m, cut, m.curve.end_s))
    t, q = dense(m.curve)
    assert np.allclose(whole.curve(t), q, atol=1e-12)


def test_a_slice_of_a_loop_wraps_and_starts_at_zero() -> None:
    loop = motion(6, loop=True)
    period = loop.curve.duration_s
    clip = cp.slice(loop, 0.5 * period, 2.25 * period)
    assert not clip.curve.periodic and clip.curve.start_s == 0.0
    t = np.linspace(0.0, 1.75 * period, 500)
    assert np.allclose(clip.curve(t), loop.curve(t + 0.5 * period), atol=1e-12)


def test_reverse_twice_time_scale_and_blend_with_itself() -> None:
    m = motion(8)
    t, q = dense(m.curve)
    assert np.allclose(cp.reverse(cp.reverse(m)).curve(t), q, atol=1e-12)
    assert np.allclose(cp.time_scale(m, 2.0).curve(2.0 * t), q, atol=1e-12)
    assert np.allclose(cp.blend(m, m, 0.3).curve(t), q, atol=1e-12)


def test_blend_takes_the_second_motions_joints_by_name() -> None:
    a = motion(9)
    b = JointCurve(a.curve, ("c", "a", "b"))  # the same columns named in another order
    mixed = cp.blend(a, b, 1.0)
    t, _ = dense(a.curve)
    assert np.allclose(mixed.curve(t), a.curve(t)[:, [1, 2, 0]], atol=1e-12)


def test_an_override_takes_the_masked_joints_over_between_its_fades() -> None:
    base, wave = motion(10), motion(11, ("b", "c"))
    over = cp.override(base, wave, mask=["b"], offset_s=0.5, fade_in_s=0.4, fade_out_s=0.4)
    t = np.linspace(0.5 + 0.4, 0.5 + wave.curve.duration_s - 0.4, 300)
    t = t[t <= base.curve.end_s]
    assert np.allclose(over.curve(t)[:, 1], wave.curve(t - 0.5)[:, 0], atol=1e-12)  # b is the wave's
    assert np.allclose(over.curve(t)[:, [0, 2]], base.curve(t)[:, [0, 2]], atol=1e-12)  # a and c the base's
    assert continuity_report(over.curve).overall == 2


def test_the_first_layer_that_breaks_a_limit_is_named() -> None:
    base = motion(12, loop=True)
    period = base.curve.duration_s
    alone = check_limits(base.curve, limits_of(("a", "b", "c"), 1e4, 1e6))
    velocity, acceleration = 1.5 * alone.max_abs_velocity_rad_s.max(), 1.5 * alone.max_abs_acceleration_rad_s2.max()
    limits = limits_of(("a", "b", "c"), velocity, acceleration)
    assert check_limits(base.curve, limits).ok
    gentle = cp.Layer(cp.oscillator(("a",), 1e-4, period), name="breathing")
    omega = 2 * math.pi / (period / 8)  # a shiver twice as fast as the limit allows
    wild = cp.Layer(
        cp.oscillator(("b",), 2 * max(velocity / omega, acceleration / omega**2), period / 8), name="shiver"
    )
    layered = cp.check_layers(base, [gentle, wild], limits)
    assert layered.breaking == 2 and layered.name == "shiver" and not layered.report.ok
    assert {v.joint for v in layered.report.violations} == {"b"}
    assert cp.check_layers(base, [gentle], limits).breaking is None


def test_a_layer_on_the_shipped_tripod_is_proven_exactly() -> None:
    walk = mk.load_motion(TRIPOD)
    base = cp.as_joint_curve(walk)
    sway = cp.oscillator(("coxa_lf", "coxa_rf"), math.radians(3.0), base.curve.duration_s)
    composed = cp.add(base, sway)
    assert composed.curve.periodic and composed.joints == base.joints
    assert continuity_report(composed.curve).overall >= continuity_report(base.curve).overall
    check = check_limits(composed.curve, walk.limits.select(composed.joints))
    _, q = dense(composed.curve, 1, 20001)
    assert np.all(np.abs(q).max(axis=0) <= check.max_abs_velocity_rad_s + 1e-9)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: cp.add(motion(1), motion(2, ("z",))), "layer 1 drives 'z', which the base motion does not"),
        (lambda: cp.add(motion(1), motion(2, ("a",)), mask=["q"]), "mask names 'q', which the layer does not drive"),
        (lambda: cp.add(motion(1, loop=True), motion(2)), "a one-shot layer on a looping base: unroll the base"),
        (lambda: cp.crossfade(motion(1), motion(2), 100.0), "overlap_s 100 is longer than a motion it joins"),
        (lambda: cp.crossfade(motion(1), motion(2), 0.2, "bouncy"), "unknown ease 'bouncy'"),
        (lambda: cp.concat(motion(1), motion(2)), "crossfade them instead"),
        (lambda: cp.slice(motion(1), 0.0, 99.0), "is outside the motion's span"),
        (lambda: cp.override(motion(1), motion(2), fade_in_s=9.0, fade_out_s=9.0), "is longer than the layer"),
        (lambda: cp.oscillator(("a",), 1.0, 0.0), "period_s must be a finite number of seconds > 0"),
        (lambda: cp.add(motion(1).curve, motion(2)), "a composition needs joint names"),
        (lambda: cp.add(motion(1), motion(2), weight="half"), "weight must be a number, got 'half'"),  # type: ignore[arg-type]
        (lambda: cp.slice(motion(1), None, 1.0), "t0_s must be a number, got None"),  # type: ignore[arg-type]
        (lambda: cp.warp(motion(1), [(0.5, -1.0)]), "times and speeds are finite and >= 0"),
        (lambda: cp.warp(motion(1), [(0.5, 0.0)]), "the last speed is 0: the motion would never end"),
        (lambda: cp.warp(motion(1), [(0.5, 2.0), (0.6, 1.0)]), "speed key 2 at 0.6 s comes before key 1's ramp"),
        (lambda: cp.warp(motion(1), [0.5, 2.0]), "speed keys are (at_s, speed) pairs"),  # type: ignore[list-item]
        (lambda: cp.warp(motion(1), cp.speed_timing([(0.0, 1.0)]).reversed()), "never decreases"),
        (lambda: cp.warp(motion(1), cp.speed_timing([(0.0, 0.1)])), "short of the motion's"),
    ],
)
def test_bad_compositions_are_input_errors_that_say_what(call: object, message: str) -> None:
    with pytest.raises(mk.InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        call()  # type: ignore[operator]


def test_bench_compose_prints_the_proof_and_the_cycle_beside_their_references() -> None:
    result = invoke(["bench", "compose", "--repeat", "2"])
    rows = [line for line in result.stdout.splitlines() if line.startswith(("compose 5", "one cycle"))]
    assert len(rows) == 4, result.output
    assert "prove the base alone" in rows[0] and "the base curve alone" in rows[1] and "6 curves apart" in rows[2]
    assert "5 live layers on the base" in rows[3] and "the base's state alone" in rows[3]
    verdicts = [v for v in ("met", "MISSED") for r in (rows[0], rows[1], rows[3]) if r.endswith(v)]
    assert len(verdicts) == 3  # each target says met or missed
    assert result.exit_code == (1 if "MISSED" in verdicts else 0), result.output


def test_starting_at_gives_the_rest_of_a_motion_or_a_loop_turned() -> None:
    m, loop = motion(13), motion(14, loop=True)
    rest = cp.starting_at(m, 0.7)
    t = np.linspace(0.0, m.curve.end_s - 0.7, 400)
    assert rest.curve.start_s == 0.0 and np.allclose(rest.curve(t), m.curve(t + 0.7), atol=1e-12)
    turned = cp.starting_at(loop, 1.3)
    assert turned.curve.periodic and turned.curve.duration_s == pytest.approx(loop.curve.duration_s)
    t = np.linspace(0.0, 3 * loop.curve.duration_s, 900)  # several periods: the seam moved too
    assert np.allclose(turned.curve(t), loop.curve(t + 1.3), atol=1e-12)
    assert continuity_report(turned.curve).overall == 2
    with pytest.raises(mk.InputError, match="start_s 99 is outside the motion's span"):
        cp.starting_at(m, 99.0)


@given(st.integers(0, 2**32 - 1))
def test_a_warp_at_speed_one_is_the_motion_and_at_a_steady_speed_a_time_scale(seed: int) -> None:
    m = motion(seed)
    same = cp.warp(m, [(0.0, 1.0)])
    t, q = dense(m.curve)
    assert same.curve.end_s == pytest.approx(m.curve.end_s) and np.allclose(same.curve(t), q, atol=1e-12)
    double = cp.warp(m, [(0.0, 2.0)], ramp_s=1e-4)  # all but the first 0.1 ms at double speed
    t2 = np.linspace(1e-4, double.curve.end_s, 500)
    twice = cp.time_scale(m, 0.5).curve
    assert np.allclose(double.curve(t2), twice(t2 - 2.5e-5), atol=1e-9)  # the ramp costs a quarter of itself


@given(st.integers(0, 2**32 - 1))
def test_a_warp_with_a_slow_in_a_pause_and_double_speed_stays_c2_and_is_checked_exactly(seed: int) -> None:
    m = motion(seed)
    keys = [(0.2, 0.5), (0.8, 0.0), (1.3, 2.0)]
    warped = cp.warp(m, keys, ramp_s=0.2)
    assert continuity_report(warped.curve).overall == 2  # a C2 motion on a C2 timing
    tau = cp.speed_timing(keys, ramp_s=0.2, reach_s=m.curve.duration_s)
    pause = np.linspace(1.0, 1.3, 50)  # the speed is 0 from 1.0 s (the ramp's end) to 1.3 s
    assert np.allclose(warped.curve(pause, 1), 0.0, atol=1e-12)
    assert np.allclose(warped.curve(pause), m.curve(tau(1.0)[0, 0]), atol=1e-12)
    t = np.linspace(0.0, warped.curve.end_s, 3001)
    assert np.allclose(warped.curve(t), m.curve(np.minimum(tau(t)[:, 0], m.curve.end_s)), atol=1e-10)
    report = check_limits(warped.curve, limits_of(m.joints, 100.0, 1000.0))
    for derivative, peak in ((1, report.max_abs_velocity_rad_s), (2, report.max_abs_acceleration_rad_s2)):
        _, sampled = dense(warped.curve, derivative, 40001)
        top = np.abs(sampled).max(axis=0)
        assert np.all(top <= peak + 1e-9) and np.allclose(top, peak, rtol=1e-3)
