"""Any move from any state (DESIGN.md, invariant 11): every kind of move, planned from random
reachable states — inside the limits and exactly on them, a position one ulp outside, a
velocity or an acceleration on its limit — plans within the limits or is refused with a
LimitError; never another exception, a NaN or a numpy warning (a RuntimeWarning is an error
in this suite)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import motionkit as mk
from motionkit.eases import EASES, eased
from motionkit.messages import Goto, Outcome, Target
from motionkit.moves import DEFAULT_JERK_TIME_S, JointState, MoveGenerator
from motionkit.planning import Planner
from motionkit.timeline import Piece, Timeline
from tests.paths import HEXAPOD, PAN_TILT, PROFILES
from tests.scripted import keeps_limits, run_script
from tests.strategies import poses

ROBOTS = {"pan-tilt": PAN_TILT, "arm": PROFILES / "arm" / "robot.toml", "hexapod": HEXAPOD}
_LIMITS = {name: mk.load_robot(path).limits() for name, path in ROBOTS.items()}
# the exact check, to rounding: what a curve planned within the limits may show
_SLACK = 1e-6


def _on_or_inside(limits: mk.JointLimits, draw: st.DrawFn) -> JointState:
    """A state the robot can be in: each joint's position inside its range, on either end or
    one ulp beyond it (a move's end evaluated); its velocity and acceleration inside their
    limits or on them, and such that no velocity limit must be crossed on the way on (as
    Ruckig asks of a state with the default jerk)."""
    n = limits.joints
    u = np.array(draw(st.lists(st.floats(0.0, 1.0), min_size=3 * n, max_size=3 * n))).reshape(3, n)
    pick = np.array(draw(st.lists(st.integers(0, 9), min_size=n, max_size=n)))
    lo, hi = limits.min_rad, limits.max_rad
    p = lo + (hi - lo) * u[0]
    p = np.select([pick == 1, pick == 2, pick == 3], [hi, lo, np.nextafter(hi, np.inf)], p)
    v_max, a_max = limits.max_velocity_rad_s, limits.max_acceleration_rad_s2
    v = v_max * (2 * u[1] - 1)
    a = a_max * (2 * u[2] - 1)
    v = np.select([pick == 4, pick == 5, pick == 6], [v_max, -v_max, 0.0], v)
    a = np.select([pick == 7, pick == 8, pick == 6], [a_max, -a_max, 0.0], a)
    jerk = a_max / DEFAULT_JERK_TIME_S
    a = np.where(np.abs(v + a * np.abs(a) / (2 * jerk)) > v_max, 0.0, a)
    # moving towards a limit too fast to stop before it is no state a proven motion is in
    stopping = v * np.abs(v) / (2 * a_max)
    v = np.where((p + stopping > hi) | (p + stopping < lo), 0.0, v)
    return JointState(p, v, a)


@st.composite
def states(draw: st.DrawFn) -> tuple[str, JointState]:
    name = draw(st.sampled_from(sorted(ROBOTS)))
    return name, _on_or_inside(_LIMITS[name], draw)


def _within(curve: mk.PiecewisePolynomial, limits: mk.JointLimits) -> bool:
    report = mk.check_limits(curve, limits)
    slack = 1 + _SLACK
    return bool(
        np.all(report.min_position_rad >= limits.min_rad - 1e-9)
        and np.all(report.max_position_rad <= limits.max_rad + 1e-9)
        and np.all(report.max_abs_velocity_rad_s <= limits.max_velocity_rad_s * slack)
        and np.all(report.max_abs_acceleration_rad_s2 <= limits.max_acceleration_rad_s2 * slack)
    )


@given(states(), st.data())
def test_a_timed_ease_from_any_state_keeps_the_limits_or_is_refused(
    case: tuple[str, JointState], data: st.DataObject
) -> None:
    name, start = case
    limits = _LIMITS[name]
    target = np.nan_to_num(data.draw(poses(limits)), nan=0.0)
    duration = data.draw(st.sampled_from([0.05, 0.3, 1.0, 2.0, 8.0]))
    ease = data.draw(st.sampled_from(EASES))
    try:
        curve, _ = eased(start.as_array(), target, limits, duration, ease)
    except mk.LimitError:
        return
    assert _within(curve, limits)
    begin = curve.evaluate([curve.start_s])[:, 0, :]
    np.testing.assert_allclose(begin, start.as_array(), atol=1e-9)  # continuous in p, v and a
    end = curve.evaluate([curve.end_s])[:, 0, :]
    np.testing.assert_allclose(end[0], target, atol=1e-9)
    assert np.abs(end[1:]).max() <= 1e-9
    assert curve.end_s >= duration * (1 - 1e-9)  # never shorter than asked


def _moving_through(generator: MoveGenerator, start: JointState, limits: mk.JointLimits) -> Timeline | None:
    """A timeline in charge of a move from ``start`` to rest at the middle of each range (a
    proven piece that passes through the state), or None where none keeps the limits."""
    try:
        curve = generator.move(start, JointState.at_rest(0.5 * (limits.min_rad + limits.max_rad)))
    except mk.LimitError:
        return None
    timeline = Timeline(generator, start)
    if curve is not None:
        timeline.replace([Piece(curve, 0.0, curve.duration_s, owner=7)])
    return timeline


@given(states(), st.data())
def test_every_goto_and_target_from_any_state_plans_within_the_limits_or_is_refused(
    case: tuple[str, JointState], data: st.DataObject
) -> None:
    name, start = case
    limits = _LIMITS[name]
    timeline = _moving_through(MoveGenerator(limits), start, limits)
    if timeline is None:
        return  # no proven motion is in this state (moving at a limit it cannot stop before)
    target = data.draw(poses(limits))
    kind = data.draw(st.sampled_from(["fast", "timed", "queued", "target"]))
    if kind == "target":
        command: Goto | Target = Target(target)
    else:
        duration = data.draw(st.sampled_from([0.1, 0.7, 3.0])) if kind == "timed" else None
        command = Goto(1, target, duration, data.draw(st.sampled_from(EASES)), kind == "queued")
    plan = Planner(limits).plan(timeline, [command], 0.0)
    refused = [e for e in plan.endings if e.outcome == Outcome.REFUSED]
    for ending in refused:  # a refusal says why in degrees
        assert "deg" in ending.message, ending.message
    if refused:
        assert plan.pieces == timeline.pieces  # and leaves the timeline as it was
        return
    for piece in plan.pieces:
        assert _within(piece.curve, limits), piece
    after = Timeline(MoveGenerator(limits))
    after.replace(plan.pieces)
    np.testing.assert_allclose(after.state(0.0), start.as_array(), atol=1e-9)  # from the state it was in


def test_a_timed_ease_begun_while_the_pan_accelerates_arrives_on_time() -> None:
    """The issue's script: goto pan 80 deg, then 0.15-0.2 s later (still accelerating) a 2 s
    minjerk goto back to 0 (an internal error from a NaN before: the ease's start-velocity
    term grew with the stretch)."""
    for wait in (0.1, 0.15, 0.2, 0.25):
        script = {
            0.0: Goto(1, np.radians([80.0, np.nan]), None, "minjerk", False),
            wait: Goto(2, np.radians([0.0, np.nan]), 2.0, "minjerk", False),
        }
        run = run_script(Path(PAN_TILT), script, wait + 2.5)
        assert keeps_limits(run)
        assert not [e for e in run.endings if e.move_id == 2], run.endings  # planned, not refused
        # its own 2 s from the switch half a cycle on: still on its way 0.1 s before, there after
        due = wait + 0.005 + 2.0
        before, after = run.goals_rad[run.t_s < due - 0.1, 0], run.goals_rad[run.t_s > due + 0.011, 0]
        assert abs(before[-1]) >= math.radians(1e-3) and np.all(after == 0.0), (wait, before[-1], after)


@pytest.mark.parametrize("quantity", ["velocity", "acceleration"])
def test_a_motion_state_on_a_limit_is_a_target_like_any_other(quantity: str) -> None:
    """Ruckig refuses a target on its own limits; the rejoin after a gap, a resume and a blend
    aim at a motion's state, which a proven motion may have on a limit."""
    limits = _LIMITS["pan-tilt"]
    generator = MoveGenerator(limits)
    v = limits.max_velocity_rad_s if quantity == "velocity" else 0.2 * limits.max_velocity_rad_s
    a = -limits.max_acceleration_rad_s2 if quantity == "acceleration" else np.zeros(2)
    target = JointState(np.zeros(2), v, a)
    curve = generator.move(JointState.at_rest(np.radians([-60.0, -30.0])), target)
    assert curve is not None and _within(curve, limits)
    np.testing.assert_allclose(curve.evaluate([curve.end_s])[:2, 0, :], [np.zeros(2), v], rtol=1e-6, atol=1e-9)


def test_almost_every_timed_ease_from_a_moving_state_keeps_its_shape() -> None:
    """The property above accepts a refusal; this says how rare one is. From 400 seeded
    reachable moving states of the pan-tilt that can stop, an eased move plans for at least
    97 % (395 of 400 with this seed), the rest left to the move generator's timed move."""
    limits = _LIMITS["pan-tilt"]
    generator = MoveGenerator(limits)
    rng = np.random.default_rng(7)
    jerk = limits.max_acceleration_rad_s2 / DEFAULT_JERK_TIME_S
    planned = tried = 0
    while tried < 400:
        p = rng.uniform(limits.min_rad, limits.max_rad)
        v = rng.uniform(-1, 1, 2) * limits.max_velocity_rad_s
        a = rng.uniform(-1, 1, 2) * limits.max_acceleration_rad_s2
        if np.any(np.abs(v + a * np.abs(a) / (2 * jerk)) > limits.max_velocity_rad_s):
            continue
        try:
            generator.stop(JointState(p, v, a))
        except mk.LimitError:
            continue  # moving at a limit too fast to stop: no proven motion is there
        tried += 1
        target = rng.uniform(limits.min_rad, limits.max_rad)
        duration = float(rng.choice([0.1, 0.5, 1.0, 2.0, 5.0]))
        try:
            curve, _ = eased(np.array([p, v, a]), target, limits, duration, str(rng.choice(EASES)))
        except mk.LimitError:
            continue
        assert _within(curve, limits)
        planned += 1
    assert planned >= 0.97 * tried, (planned, tried)


def test_a_burst_keeps_what_a_replaced_partial_goto_asked() -> None:
    """Two partial gotos planned as one batch (a burst): the second replaces the first before it
    began, and the joint the second does not name keeps the first's target (it kept the old one
    before: the first's targets were lost)."""
    burst = [
        Goto(1, np.radians([40.0, np.nan]), None, "minjerk", False),
        Goto(2, np.radians([np.nan, 20.0]), None, "minjerk", False),
    ]
    run = run_script(Path(PAN_TILT), {0.05: burst}, 1.5)
    np.testing.assert_allclose(np.degrees(run.goals_rad[-1]), [40.0, 20.0], atol=1e-3)
    assert [(e.move_id, e.outcome) for e in run.endings] == [(1, Outcome.REPLACED)]
    assert keeps_limits(run)


def test_a_refused_move_in_a_burst_replaces_nothing() -> None:
    """A strict timed goto the limits refuse, planned in one batch with the goto before it: the
    refusal changes nothing, so the first goto goes ahead (before, it was dropped as replaced)."""
    burst = [
        Goto(1, np.radians([40.0, np.nan]), None, "minjerk", False),
        Goto(2, np.radians([np.nan, 40.0]), 0.05, "minjerk", False, strict=True),  # 40 deg in 50 ms: no
    ]
    run = run_script(Path(PAN_TILT), {0.05: burst}, 1.5)
    outcomes = {e.move_id: e.outcome for e in run.endings}
    assert outcomes == {2: Outcome.REFUSED}, run.endings
    np.testing.assert_allclose(np.degrees(run.goals_rad[-1]), [40.0, 0.0], atol=1e-3)
    assert keeps_limits(run)
