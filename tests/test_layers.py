"""Layers on a live robot: the sum each cycle, its proof before it starts, and the loop that runs it.

The loop is run here on a fake clock and the servo model (no real time): what it sends is the
judge, as in tests/test_player.py; tests/test_live.py runs layers on a real live robot.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import motionkit as mk
from motionkit import compose as cp
from motionkit.curve import JointCurve, PiecewisePolynomial
from motionkit.errors import LimitError
from motionkit.layers import (
    LayerSum,
    LiveLayer,
    Peaks,
    contribution_peaks,
    eased_weight,
    faded_in_again,
    headroom,
    joined,
    prove,
    reserved,
    timeline_peaks,
)
from motionkit.messages import Goto, LayerChange, LayerStart
from motionkit.moves import JointState, MoveGenerator
from motionkit.planning import Planner
from motionkit.timeline import Timeline, hold
from tests.paths import ROOT
from tests.scripted import Stall, keeps_limits, run_script

PAN_TILT = ROOT / "profiles" / "pan-tilt" / "robot.toml"
RATE_HZ = 100.0


def sampled(layer_state: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Central differences of sampled positions: velocity and acceleration inside."""
    v = np.gradient(layer_state, t, axis=0)
    return v, np.gradient(v, t, axis=0)


def breathing(amplitude_deg: float = 4.0, period_s: float = 2.0) -> JointCurve:
    return cp.oscillator(("tilt",), math.radians(amplitude_deg), period_s)


def test_a_layer_adds_its_weighted_curve_with_the_product_rule_and_its_peaks_are_exact() -> None:
    robot = mk.load_robot(PAN_TILT)
    planner = Planner(robot.limits())
    timeline = pipeline_timeline(robot)
    plan = planner.plan_layer(timeline, (), 0, LayerStart(1, breathing(), 0.8, 0.7), 0.3)
    assert plan.layers is not None
    (layer,) = plan.layers
    t = np.linspace(0.0, 3.0, 30001)
    state = np.zeros((t.size, 3, 2))
    summed = LayerSum((layer,), 2)
    for k, tk in enumerate(t):
        summed.add_to(state[k], float(tk))
    assert np.all(state[t <= 0.3] == 0.0)  # nothing before it starts
    v, a = sampled(state[:, 0, 1], t)
    inside = slice(5, -5)
    assert np.allclose(state[inside, 1, 1], v[inside], atol=1e-4)  # p, v and a agree: C2 through the fade
    assert np.allclose(state[inside, 2, 1], a[inside], atol=2e-2)
    after = t > 1.0  # faded in: weight 0.8 of the sine
    sine = 0.8 * math.radians(4.0) * np.sin(2 * math.pi * (t[after] - 0.3) / 2.0)
    assert np.allclose(state[after, 0, 1], sine, atol=1e-6)
    peaks = contribution_peaks(layer, 0.3, 2)
    assert peaks.velocity[1] >= np.abs(state[:, 1, 1]).max() - 1e-12
    assert peaks.velocity[1] == pytest.approx(np.abs(state[:, 1, 1]).max(), rel=1e-3)
    assert peaks.acceleration[1] == pytest.approx(np.abs(state[:, 2, 1]).max(), rel=1e-3)
    assert peaks.high_rad[1] == pytest.approx(state[:, 0, 1].max(), rel=1e-6) and peaks.velocity[0] == 0.0


def one_layer_alone(layer: LiveLayer, t: float, joints: int) -> np.ndarray:
    """One layer's p, v, a at loop time ``t`` by the curves' array evaluation: the reference a
    layer sum is held to (before its envelope starts: nothing; a one-shot outside its span: held
    there, at rest)."""
    out = np.zeros((3, joints))
    env = layer.envelope
    if t <= env.start_s:
        return out
    w = env.evaluate([min(t, env.end_s)])[:, 0, 0] if t < env.end_s else np.array([layer.weight, 0.0, 0.0])
    curve = layer.curve
    local = curve.start_s + t - layer.t0_s
    q = curve.evaluate([local if curve.periodic else min(max(local, curve.start_s), curve.end_s)])[:, 0, :]
    if not curve.periodic and not curve.start_s < local < curve.end_s:
        q[1:] = 0.0
    out[:, layer.columns] = np.array([[w[0], 0.0, 0.0], [w[1], w[0], 0.0], [w[2], 2.0 * w[1], w[0]]]) @ q
    return out


def test_the_layers_sum_is_each_layer_alone_added_up() -> None:
    """Five layers of other kinds at once (loops and one-shots, cubic and quintic, on joints in
    another order, faded in, mid-fade, not begun): the sum in one product is each alone, added."""
    joints = 6
    wave = cp.oscillator(("a", "b"), [0.1, 0.2], 1.3).curve  # a quintic loop
    knots = np.array([0.0, 0.4, 1.0, 1.7])
    cubic = PiecewisePolynomial(knots, np.random.default_rng(5).normal(size=(4, 3, 3)))  # a one-shot
    nothing = Peaks.none(joints)

    def live(curve: PiecewisePolynomial, columns: list[int], t0: float, envelope: PiecewisePolynomial) -> LiveLayer:
        target = float(envelope.evaluate([envelope.end_s])[0, 0, 0])
        return LiveLayer(1, np.array(columns), curve, t0, envelope, math.inf, nothing, target)

    layers = (
        live(wave, [4, 1], 0.2, eased_weight(np.zeros(3), 0.8, 0.0, 0.5)),  # faded in long before
        live(wave, [0, 2], 1.0, eased_weight(np.zeros(3), 1.0, 2.0, 1.5)),  # mid-fade at t = 2.6
        live(cubic, [5, 3, 0], 2.3, eased_weight(np.zeros(3), -0.5, 2.3, 0.2)),  # a one-shot under way
        live(cubic, [1, 2, 3], 0.0, eased_weight(np.zeros(3), 0.3, 0.1, 0.3)),  # a one-shot long over
        live(wave, [5, 4], 0.0, eased_weight(np.zeros(3), 1.0, 9.0, 0.5)),  # not begun
    )
    summed = LayerSum(layers, joints)
    for t in (2.6, 2.95, 3.4, 7.77):
        state = np.zeros((3, joints))
        summed.add_to(state, t)
        alone = sum(one_layer_alone(layer, t, joints) for layer in layers)
        assert np.allclose(state, alone, rtol=1e-12, atol=1e-12), t
        assert np.any(state[1:] != 0.0)  # something moves, at every one of these times
    # layers that end, and one faded in again after a gap: the loop keeps the table it had
    again = (layers[0], faded_in_again(layers[1], 7.5), layers[4])
    kept = LayerSum(again, joints, reuse=summed)
    assert kept.table is summed.table
    for t in (7.6, 9.2):
        state = np.zeros((3, joints))
        kept.add_to(state, t)
        assert np.allclose(state, sum(one_layer_alone(layer, t, joints) for layer in again), rtol=1e-12, atol=1e-12)
    other = live(cubic, [0, 1, 2], 0.0, eased_weight(np.zeros(3), 1.0, 0.0, 0.1))  # a curve not laid out
    assert LayerSum((layers[0], other), joints, reuse=summed).table is not summed.table
    steady = LayerSum(layers[:2], joints)  # both loops at their weights: the weights fold in
    for t in (7.77, 8.1):
        state = np.ones((3, joints))
        steady.add_to(state, t)
        alone = 1.0 + sum(one_layer_alone(layer, t, joints) for layer in layers[:2])
        assert np.allclose(state, alone, rtol=1e-12, atol=1e-12), t


def test_a_weight_changed_mid_fade_stays_c2() -> None:
    fade = eased_weight(np.zeros(3), 1.0, 10.0, 0.5)
    mid = fade.evaluate([10.2])[:, 0, 0]
    envelope = joined(fade, eased_weight(mid, 0.25, 10.2, 0.4))
    before, after = envelope.evaluate([10.2 - 1e-9])[:, 0, 0], envelope.evaluate([10.2 + 1e-9])[:, 0, 0]
    assert np.allclose(before, after, atol=1e-6)
    assert envelope.evaluate([10.6])[:, 0, 0] == pytest.approx([0.25, 0.0, 0.0], abs=1e-9)


def pipeline_timeline(robot: mk.Robot) -> Timeline:
    """A timeline holding the pan-tilt at 0, planned with its limits."""
    return Timeline(MoveGenerator(robot.limits()), JointState.at_rest(np.zeros(2)))


def test_a_layer_that_would_break_a_limit_is_refused_with_the_joint_and_the_amounts() -> None:
    robot = mk.load_robot(PAN_TILT)
    limits = robot.limits()
    planner = Planner(limits)
    timeline = pipeline_timeline(robot)
    top = math.degrees(limits.max_velocity_rad_s[1])
    fast = cp.oscillator(("tilt",), math.radians(top * 0.2 / (2 * math.pi) * 1.5), 0.2)  # 1.5 x the velocity limit
    with pytest.raises(
        LimitError, match=r"the layer would break a limit: tilt would reach [\d.]+ deg/s, over its limit"
    ):
        planner.plan_layer(timeline, (), 0, LayerStart(1, fast, 1.0, 0.5), 0.1)
    edge = math.degrees(limits.max_rad[1])
    timeline.replace([hold(np.array([0.0, math.radians(edge - 1.0)]), 0.0)])
    with pytest.raises(LimitError, match=r"tilt would reach [\d.]+ deg, beyond its limit of [\d.]+ deg"):
        planner.plan_layer(timeline, (), 0, LayerStart(1, breathing(4.0), 1.0, 0.5), 0.1)


def test_moves_planned_beside_a_layer_keep_the_limits_for_the_sum() -> None:
    """The move generator beside a layer plans within what it leaves: the goto's peaks plus the
    layer's are within the robot's limits (the triangle inequality, so at every instant)."""
    robot = mk.load_robot(PAN_TILT)
    limits = robot.limits()
    planner = Planner(limits)
    timeline = pipeline_timeline(robot)
    plan = planner.plan_layer(timeline, (), 0, LayerStart(1, breathing(6.0, 1.5), 1.0, 0.5), 0.1)
    assert plan.layers is not None
    planner.beside(plan.layers)
    taken = reserved(plan.layers, 2)
    room = headroom(limits, taken)
    assert room.max_velocity_rad_s[1] < limits.max_velocity_rad_s[1]  # the tilt's room shrinks; the pan's does not
    assert room.max_velocity_rad_s[0] == limits.max_velocity_rad_s[0]
    assert room.max_rad[1] == pytest.approx(limits.max_rad[1] - taken.high_rad[1])
    goto = Goto(2, np.radians([0.0, 30.0]), None, "minjerk", False)  # the tilt alone: a move of its own
    moved = planner.plan(timeline, [goto], 0.2)
    assert not moved.endings
    base = timeline_peaks([p.curve for p in moved.pieces], 2)
    assert prove(limits, base, taken) is None
    used = max(base.velocity[1] / room.max_velocity_rad_s[1], base.acceleration[1] / room.max_acceleration_rad_s2[1])
    assert used > 0.9  # and it used the room it had


def run_layered(
    script: dict[float, object], until_s: float, stop_at: float | None = None
) -> tuple[np.ndarray, np.ndarray, mk.JointLimits, list[tuple[int, bool, str, float]]]:
    """The pan-tilt's loop at 100 Hz on the servo model and a fake clock, the script's commands
    planned and taken as the live robot does (tests/scripted.py): the goals' times and angles,
    the limits and the layers' endings."""
    run = run_script(PAN_TILT, script, until_s, RATE_HZ, stop_at)
    return run.t_s, run.goals_rad, run.limits, run.layer_endings


def test_the_loop_adds_a_breathing_layer_to_a_goto_and_the_goals_keep_every_limit() -> None:
    """A breath fades in on the tilt, a goto swings both joints through it, the breath fades out:
    the goals sent are the goto plus the breath, and their differences keep every limit."""
    script = {
        0.1: LayerStart(1, breathing(5.0, 1.2), 1.0, 0.6),
        1.0: Goto(2, np.radians([70.0, 40.0]), None, "minjerk", False),
        4.0: LayerChange(1, 3, 0.0, 0.8, True),
    }
    t, goals, limits, endings = run_layered(script, until_s=6.0)
    v = np.diff(goals, axis=0) / np.diff(t)[:, None]
    a = np.diff(v, axis=0) / (0.5 * (t[2:] - t[:-2]))[:, None]
    rounding = 2 * math.radians(5e-4) * RATE_HZ  # the log's rounding of angles
    assert np.all(np.abs(v) <= limits.max_velocity_rad_s * (1 + 1e-6) + rounding)
    assert np.all(np.abs(a) <= limits.max_acceleration_rad_s2 * (1 + 1e-6) + 2 * rounding * RATE_HZ)
    wobble = goals[(t > 0.8) & (t < 1.0), 1]
    assert np.ptp(wobble) > math.radians(2.0)  # the breath is in the goals
    assert np.allclose(goals[-1], np.radians([70.0, 40.0]), atol=math.radians(1e-3))  # and gone at the end
    assert endings and endings[0][:3] == (1, True, "faded out")


def test_a_stop_ends_the_layers_and_brings_their_sum_to_rest_within_the_limits() -> None:
    script = {0.1: LayerStart(1, breathing(8.0, 0.9), 1.0, 0.6)}
    t, goals, limits, endings = run_layered(script, until_s=9.0, stop_at=1.05)  # the breath at full speed
    v = np.diff(goals, axis=0) / np.diff(t)[:, None]
    rounding = 2 * math.radians(5e-4) * RATE_HZ
    assert np.all(np.abs(v) <= limits.max_velocity_rad_s * (1 + 1e-6) + rounding)
    assert np.abs(v[-1]).max() < 1e-3 and np.abs(v[t[1:] > 1.05]).max() > 0.5  # brought to rest from full speed
    assert t[-1] < 3.0  # the stop, not the end of the script, ended it
    assert endings == [(1, False, "stopped: the robot stopped to rest", endings[0][3])]


def test_a_fade_out_faster_than_the_limits_allow_is_lengthened_and_says_so() -> None:
    robot = mk.load_robot(PAN_TILT)
    planner = Planner(robot.limits())
    timeline = pipeline_timeline(robot)
    started = planner.plan_layer(timeline, (), 0, LayerStart(1, breathing(10.0, 0.8), 1.0, 0.5), 0.1)
    assert started.layers is not None
    change = planner.plan_layer(timeline, started.layers, 1, LayerChange(1, 2, 0.0, 0.05, True), 1.0)
    (ending,) = change.endings
    assert ending.move_id == 2 and "fading out over" in ending.message and "instead of 0.05 s" in ending.message
    assert change.layers is not None and change.layers[0].ends_s > 1.05


def test_a_one_shot_layer_must_end_at_rest() -> None:
    robot = mk.load_robot(PAN_TILT)
    planner = Planner(robot.limits())
    ramp = JointCurve(PiecewisePolynomial(np.array([0.0, 1.0]), np.array([[[0.0]], [[0.1]]])), ("pan",))
    with pytest.raises(LimitError, match="a one-shot layer must end at rest"):
        planner.plan_layer(pipeline_timeline(robot), (), 0, LayerStart(1, ramp, 1.0, 0.5), 0.1)


def test_after_a_gap_in_the_goals_a_layer_fades_in_again_from_where_the_robot_stood() -> None:
    """The host stalls 0.1 s mid-breath (the loop finds a gap: the servos stood at the last
    goal): the breath is not lost, it fades in again from 0 over its own fade, and the goals on
    either side of the gap keep every limit; across it, no jump."""
    script = {0.1: LayerStart(1, breathing(5.0, 1.2), 1.0, 0.5), 1.5: Stall(0.1)}
    run = run_script(PAN_TILT, script, until_s=4.0)
    t, q = run.t_s, run.goals_rad
    gap = int(np.argmax(np.diff(t)))
    assert np.diff(t)[gap] > 0.09
    before, after = slice(0, gap + 1), slice(gap + 1, None)
    assert keeps_limits(run, t_s=t[before], goals=q[before]) and keeps_limits(run, t_s=t[after], goals=q[after])
    assert np.abs(q[gap + 1] - q[gap]).max() <= run.limits.max_velocity_rad_s.max() * 0.01  # a period's full speed
    again = q[(t > t[gap] + 1.0) & (t < t[gap] + 2.2), 1]
    assert np.ptp(again) > math.radians(8.0)  # breathing at full weight again (5 deg either way)
    assert [e[:3] for e in run.layer_endings] == [(1, False, "stopped: the robot stopped to rest")]  # at the end only
