"""The move generator: from any state to a target state, within the limits, by the exact check."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import motionkit as mk
import motionkit.moves
from motionkit.moves import JointState, MoveGenerator
from tests.clirun import invoke

ROOT_PROFILES = ["hexapod/tripod", "hexapod/walk", "quadruped/trot", "pan-tilt/scan", "arm/pick-and-place"]


def limits_for(joints: int, seed: int, jerk: bool) -> mk.JointLimits:
    rng = np.random.default_rng(seed)
    return mk.JointLimits(
        min_rad=-rng.uniform(0.5, 2.0, joints),
        max_rad=rng.uniform(0.5, 2.0, joints),
        max_velocity_rad_s=rng.uniform(1.0, 6.0, joints),
        max_acceleration_rad_s2=rng.uniform(5.0, 60.0, joints),
        max_jerk_rad_s3=rng.uniform(100.0, 3000.0, joints) if jerk else None,
        names=tuple(f"j{k}" for k in range(joints)),
    )


def state_on_a_move(generator: MoveGenerator, rng: np.random.Generator) -> JointState:
    """A state a proven motion can be in: somewhere along a move between two random states,
    often at full speed, at full acceleration, or heading for a position limit."""
    limits = generator.limits
    lo, hi = limits.min_rad, limits.max_rad
    a = JointState.at_rest(rng.uniform(lo, hi))
    end = rng.choice([lo, hi], axis=0) * rng.choice([1.0, 0.999], size=limits.joints)  # some to a limit
    b = JointState(end, np.zeros(limits.joints), np.zeros(limits.joints))
    curve = generator.move(a, b)
    assert curve is not None
    return JointState.of(curve, float(rng.uniform(curve.start_s, curve.end_s)))


def target_for(limits: mk.JointLimits, rng: np.random.Generator, kind: str) -> JointState:
    p = rng.uniform(limits.min_rad * 0.9, limits.max_rad * 0.9)
    if kind == "rest":
        return JointState.at_rest(p)
    # moving: away from the nearer limit, so the motion that follows can go on
    toward_middle = np.where(p > 0, -1.0, 1.0)
    v = toward_middle * rng.uniform(0, 0.8, limits.joints) * limits.max_velocity_rad_s
    return JointState(p, v, np.zeros(limits.joints))


def assert_move(curve: mk.PiecewisePolynomial, start: JointState, target: JointState, limits: mk.JointLimits) -> None:
    report = mk.check_limits(curve, limits)
    assert report.ok, report.violations[0]
    begin, end = curve.evaluate([curve.start_s, curve.end_s]).transpose(1, 0, 2)
    np.testing.assert_allclose(begin, start.as_array(), atol=1e-8)  # continuous at the join: p, v, a
    np.testing.assert_allclose(end, target.as_array(), atol=1e-7)  # and it ends in the target state
    assert mk.continuity_report(curve).label() in ("C2", "C3", "C∞")


@pytest.mark.parametrize("jerk", [True, False])
@settings(max_examples=60)
@given(seed=st.integers(0, 2**32 - 1), joints=st.integers(1, 18), kind=st.sampled_from(["rest", "moving"]))
def test_a_move_from_any_reachable_state_keeps_the_limits_and_ends_at_its_target(
    jerk: bool, seed: int, joints: int, kind: str
) -> None:
    rng = np.random.default_rng(seed)
    generator = MoveGenerator(limits_for(joints, seed, jerk))
    start = state_on_a_move(generator, rng)
    target = target_for(generator.limits, rng, kind)
    try:
        curve = generator.move(start, target)
    except mk.LimitError as err:
        # refused only where no move can keep the position limits: check that this is so, by
        # the stop alone (time-optimal, so nothing brakes sooner) or the target's own overshoot
        assert "position limits" in str(err) or "too fast to stop" in str(err), err
        assert kind == "moving" or "too fast to stop" in str(err)
        return
    assert curve is not None
    assert_move(curve, start, target, generator.limits)


@settings(max_examples=40)
@given(seed=st.integers(0, 2**32 - 1), joints=st.integers(1, 18), jerk=st.booleans())
def test_a_stop_from_any_state_of_a_move_keeps_the_limits_and_ends_at_rest(seed: int, joints: int, jerk: bool) -> None:
    rng = np.random.default_rng(seed)
    generator = MoveGenerator(limits_for(joints, seed, jerk))
    start = state_on_a_move(generator, rng)
    curve = generator.stop(start)
    if start.is_at_rest:
        assert curve is None
        return
    assert curve is not None
    report = mk.check_limits(curve, generator.limits)
    assert report.ok, report.violations[0]
    begin, end = curve.evaluate([curve.start_s, curve.end_s]).transpose(1, 0, 2)
    np.testing.assert_allclose(begin, start.as_array(), atol=1e-8)
    np.testing.assert_allclose(end[1:], 0.0, atol=1e-8)
    # no stop is shorter than braking at full deceleration from the state's speed
    limits = generator.limits
    assert curve.duration_s >= np.max(np.abs(start.velocities_rad_s) / limits.max_acceleration_rad_s2) - 1e-9


def test_states_at_full_speed_and_at_the_limits_move_and_stop() -> None:
    limits = limits_for(6, 1, jerk=True)
    generator = MoveGenerator(limits)
    top = limits.max_velocity_rad_s * 0.999999
    # at full speed, no acceleration, in the middle of the range
    cruising = JointState(np.zeros(6), top, np.zeros(6))
    for target in (JointState.at_rest(limits.max_rad * 0.5), JointState.at_rest(limits.min_rad * 0.5)):
        curve = generator.move(cruising, target)
        assert curve is not None
        assert_move(curve, cruising, target, limits)
    # standing at a limit
    at_limit = JointState.at_rest(limits.max_rad)
    curve = generator.move(at_limit, JointState.at_rest(limits.min_rad))
    assert curve is not None
    assert_move(curve, at_limit, JointState.at_rest(limits.min_rad), limits)


def test_a_state_heading_for_a_limit_brakes_first() -> None:
    """Time-optimal, the move to a target behind the joint would run past its upper limit; the
    generator stops it first (it still ends at the target, within the range)."""
    limits = mk.JointLimits(
        min_rad=[-1.0], max_rad=[0.3], max_velocity_rad_s=[3.0], max_acceleration_rad_s2=[20.0], max_jerk_rad_s3=[400.0]
    )
    start = JointState([0.0], [2.9], [0.0])  # stops after about 0.29 rad at best
    target = JointState.at_rest([0.05])
    curve = mk.moves.move(start, target, limits)
    assert curve is not None
    assert_move(curve, start, target, limits)
    assert float(curve(curve.start_s + np.linspace(0, curve.duration_s, 500)).max()) <= 0.3 + 1e-9


def test_a_target_outside_the_limits_is_refused_naming_the_joint() -> None:
    limits = limits_for(3, 2, jerk=False)
    target = np.array([0.0, float(limits.max_rad[1]) + 0.1, 0.0])
    with pytest.raises(mk.LimitError, match=r"the target of joint j1, [\d.]+ deg, is outside its limits"):
        mk.moves.move(JointState.at_rest(np.zeros(3)), JointState.at_rest(target), limits)


def test_a_state_too_fast_to_stop_before_a_limit_is_refused_naming_the_joint() -> None:
    limits = mk.JointLimits(min_rad=[-1.0], max_rad=[0.1], max_velocity_rad_s=[3.0], max_acceleration_rad_s2=[20.0])
    with pytest.raises(mk.LimitError, match=r"joint joint 0 moves at 171.9 deg/s towards its limit, too fast to stop"):
        mk.moves.stop(JointState([0.0], [3.0], [0.0]), limits)


def test_the_target_itself_is_nothing_to_move_and_rest_is_nothing_to_stop() -> None:
    limits = limits_for(4, 3, jerk=True)
    here = JointState.at_rest(np.full(4, 0.2))
    assert mk.moves.move(here, here, limits) is None
    assert mk.moves.stop(here, limits) is None
    moving = JointState(np.full(4, 0.2), np.full(4, 0.5), np.zeros(4))
    assert mk.moves.move(moving, moving, limits) is None


def test_a_timed_move_takes_its_time_where_the_limits_allow_and_longer_where_not() -> None:
    limits = limits_for(2, 4, jerk=True)
    a, b = JointState.at_rest([0.0, 0.0]), JointState.at_rest([0.4, -0.3])
    fastest = mk.moves.move(a, b, limits)
    assert fastest is not None
    slow = mk.moves.move(a, b, limits, duration_s=fastest.duration_s * 3)
    assert slow is not None and slow.duration_s == pytest.approx(fastest.duration_s * 3)
    assert_move(slow, a, b, limits)
    hurried = mk.moves.move(a, b, limits, duration_s=fastest.duration_s / 2)
    assert hurried is not None and hurried.duration_s == pytest.approx(fastest.duration_s)


@pytest.mark.parametrize("duration_s", [90.0, 101.0, 1000.0, 2000.0, 3000.0, 7600.0, 1e4])
@pytest.mark.parametrize("kind", ["rest", "moving"])
def test_a_long_timed_move_takes_exactly_its_time_at_any_length(duration_s: float, kind: str) -> None:
    # Ruckig's time-synchronised profiles round beyond 1e-9 rad at about 1,000 s, fail to
    # synchronise at 3,000 s and are refused past 7,600 s: one answer at every length
    limits = limits_for(3, 5, jerk=True)
    rng = np.random.default_rng(6)
    start = state_on_a_move(MoveGenerator(limits), rng)
    target = target_for(limits, rng, kind)
    curve = mk.moves.move(start, target, limits, duration_s=duration_s)
    assert curve is not None and curve.duration_s == pytest.approx(duration_s, rel=1e-12)
    assert_move(curve, start, target, limits)
    jerk = np.abs(curve.evaluate(np.linspace(curve.start_s, curve.end_s, 20001), (3,))[0]).max(axis=0)
    assert np.all(jerk <= limits.max_jerk_rad_s3 * (1 + 1e-6))


def test_a_move_longer_than_ruckig_plans_is_a_limit_error_not_a_crash() -> None:
    # the time-optimal move itself would take longer than 7,600 s: Ruckig's -101
    limits = mk.JointLimits(
        min_rad=np.array([-3.0, -3.0]),
        max_rad=np.array([3.0, 3.0]),
        max_velocity_rad_s=np.array([1e-4, 1.0]),
        max_acceleration_rad_s2=np.array([1.0, 1.0]),
    )
    with pytest.raises(mk.LimitError, match="longer than the 7,600 s the move generator plans"):
        mk.moves.move(JointState.at_rest([-2.0, 0.0]), JointState.at_rest([2.0, 1.0]), limits)


@pytest.mark.parametrize("name", ROOT_PROFILES)
def test_every_state_of_the_shipped_motions_stops_and_moves_home(name: str) -> None:
    motion = mk.load_motion(f"profiles/{name}.toml")
    curve, limits = motion.curve(), motion.limits
    generator = MoveGenerator(limits)
    home = JointState.of(curve, curve.start_s)
    for t in np.linspace(curve.start_s, curve.end_s, 60):
        state = JointState.of(curve, float(t))
        stop = generator.stop(state)
        if stop is not None:
            assert mk.check_limits(stop, limits).ok, (name, t)
        move = generator.move(state, home)
        if move is not None:
            assert_move(move, state, home, limits)


def test_the_conversion_is_exact_against_the_generator_itself() -> None:
    """Ruckig's own trajectory sampled, against our PiecewisePolynomial of it."""
    limits = limits_for(5, 5, jerk=True)
    generator = MoveGenerator(limits)
    rng = np.random.default_rng(5)
    start = state_on_a_move(generator, rng)
    target = target_for(limits, rng, "rest")
    curve = generator.move(start, target)
    assert curve is not None
    trajectory = generator.ruckig_trajectory  # the direct move's (no brake first was needed)
    for t in np.linspace(0, curve.duration_s, 41):
        p, v, a = trajectory.at_time(float(t))
        np.testing.assert_allclose(curve.evaluate([t])[:, 0, :], np.array([p, v, a]), atol=1e-10)
    assert math.isclose(curve.duration_s, trajectory.duration)


def test_bench_moves_prints_every_kind_beside_ruckig_with_its_verdict() -> None:

    result = invoke(["bench", "moves", "--plans", "20", "--robot", "profiles/pan-tilt/robot.toml"])
    rows = [line.split() for line in result.stdout.splitlines() if line.split()[-1:] in (["met"], ["MISSED"])]
    assert [" ".join(r[:2]) for r in rows] == ["rest to", "moving to", "moving to", "stop to"], result.output
    assert result.exit_code == (1 if any(r[-1] == "MISSED" for r in rows) else 0), result.output
    for row in rows:
        ratio_p50, ratio_max = float(row[-5]), float(row[-4])
        assert math.isnan(ratio_max) or 1.0 - 1e-9 <= ratio_p50 <= ratio_max  # never shorter than time-optimal
    assert "targets: one plan for 2 joints within 1 ms (p99)" in result.stdout


def test_states_apart_only_by_a_long_runs_rounding_need_no_move() -> None:
    """A rejoin late in a long run once asked Ruckig for a move between states 1e-14 rad and
    3e-11 rad/s apart, which it could not synchronise: "no move within the limits", with a
    3 KB dump of its input. Such states are the same for a move; and Ruckig's own words come
    without its input dump."""
    from tests.paths import HEXAPOD

    generator = MoveGenerator(mk.load_robot(HEXAPOD).limits())
    rng = np.random.default_rng(0)
    p = np.radians(rng.uniform(-20, 20, 18))
    for _ in range(300):
        dp, dv, da = (10 ** rng.uniform(-16, -9) for _ in range(3))
        near = JointState(
            p + rng.choice([-1, 0, 1], 18) * dp, rng.choice([-1, 0, 1], 18) * dv, rng.choice([-1, 0, 1], 18) * da
        )
        for start, target in ((JointState.at_rest(p), near), (near, JointState.at_rest(p))):
            curve = generator.move(start, target)  # never raises
            if curve is not None:
                assert curve.duration_s < 1e-3
    with pytest.raises(mk.LimitError) as refused:
        generator.move(JointState(p, np.full(18, 1e3), np.zeros(18)), JointState.at_rest(p))
    assert "input:" not in str(refused.value) and len(str(refused.value)) < 400, str(refused.value)


def test_a_move_on_the_boundary_between_ruckigs_profiles_is_planned() -> None:
    """A rest-to-rest move of exactly the distance at which a profile that just reaches the
    acceleration limit turns into one that holds it (2 a^3 / j^2, of the limits Ruckig is
    given): Ruckig 0.19's calculation fails there ("error in step 1"), which ended a live
    robot's playback after a gap (the random state machine found it on the arm). It is
    planned with limits a millionth inside, and keeps the limits."""
    limits = mk.JointLimits(
        np.array([-math.pi]), np.array([math.pi]), np.array([math.pi]), np.array([math.radians(1200.0)])
    )
    generator = MoveGenerator(limits)
    a = float(generator.ruckig_input.max_acceleration[0])
    j = float(generator.ruckig_input.max_jerk[0])
    for distance in (2 * a**3 / j**2, 0.10471974464768442):
        curve = generator.move(JointState.at_rest(np.array([-distance])), JointState.at_rest(np.array([0.0])))
        assert curve is not None and mk.check_limits(curve, limits).ok
        np.testing.assert_allclose(curve.state_at(curve.end_s)[0], [0.0], atol=1e-12)
