"""Places and straight lines on a robot: motionkit.cartesian, and the live robot's place, goto
to a place, look_at, track and move_linear, judged on the emulated chain by what it received
(the goals on the wire, through the URDF's forward kinematics)."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.cartesian import LINE_TOLERANCE_M, description_of, straight_line
from motionkit.kinematics import link_frames
from motionkit.live import connect
from motionkit.messages import Goto, Play
from tests.judge import goal_writes, judge
from tests.paths import PAN_TILT, ROOT
from tests.stepped import SteppedRobot

ARM = ROOT / "profiles" / "arm" / "robot.toml"
ARM_JOINTS = ("base_yaw", "shoulder", "elbow", "wrist_pitch", "wrist_roll")
HOME_DEG = [0.0, -30.0, 90.0, 30.0, 0.0, 0.0]


def distance_to_segment(x: np.ndarray, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    line = goal - start
    along = np.clip((x - start) @ line / float(line @ line), 0.0, 1.0)
    return np.linalg.norm(x - (start + along[:, None] * line), axis=1)


@pytest.mark.parametrize(
    ("link", "offset", "hold"),
    [("hand", [0.0, 0.1, -0.05], False), ("hand", [0.05, 0.0, -0.08], True), ("fingertip", [-0.06, 0.0, -0.1], False)],
)
def test_a_straight_line_stays_within_half_a_millimetre_and_every_limit(
    link: str, offset: list[float], hold: bool
) -> None:
    robot = mk.load_robot(ARM)
    description = description_of(robot)
    present = dict(zip(robot.names, np.radians(HOME_DEG), strict=True))
    start = link_frames(description, present)[link][0]
    goal = start[:3, 3] + offset
    line = straight_line(description, robot, present, link, goal, 0.1, robot.limits(), ARM_JOINTS, hold)
    curve, joints = line.motion.curve, line.motion.joints
    assert mk.check_limits(curve, robot.limits().select(joints)).ok  # exactly
    t = np.linspace(curve.start_s, curve.end_s, 20_001)  # densely, beside the line's own judging
    q = curve(t)
    frames = link_frames(description, {**present, **{n: q[:, j] for j, n in enumerate(joints)}})[link]
    assert distance_to_segment(frames[:, :3, 3], start[:3, 3], goal).max() <= LINE_TOLERANCE_M
    assert np.allclose(frames[0, :3, 3], start[:3, 3], atol=1e-6) and np.allclose(frames[-1, :3, 3], goal, atol=1e-5)
    speed = np.linalg.norm(np.diff(frames[:, :3, 3], axis=0), axis=1) / np.diff(t)
    assert speed.max() <= 0.1 * 1.01  # the Cartesian speed asked, at most
    assert np.allclose(curve([curve.start_s, curve.end_s], 1), 0.0, atol=1e-9)  # rest to rest
    if hold:
        assert np.allclose(frames[:, :3, :3], start[:3, :3], atol=1e-3)


def test_a_line_out_of_reach_or_too_fast_is_refused_saying_why() -> None:
    robot = mk.load_robot(ARM)
    description = description_of(robot)
    present = dict(zip(robot.names, np.radians(HOME_DEG), strict=True))
    with pytest.raises(mk.InputError, match=r"the line from .* leaves the reach of link 'hand' \d+\.\d mm along"):
        straight_line(description, robot, present, "hand", [0.0, 0.0, 1.0], 0.1, robot.limits(), ARM_JOINTS)
    with pytest.raises(mk.InputError, match="speed_m_s must be within"):
        straight_line(description, robot, present, "hand", [0.2, 0.0, 0.2], math.nan, robot.limits(), ARM_JOINTS)
    with pytest.raises(mk.InputError, match="out of reach"):  # five joints cannot hold a turn and move sideways
        straight_line(description, robot, present, "hand", [0.1, -0.08, 0.35], 0.1, robot.limits(), ARM_JOINTS, True)
    fast = straight_line(description, robot, present, "hand", [0.2, 0.1, 0.2], 5.0, robot.limits(), ARM_JOINTS)
    assert fast.slowed_by > 1.0 and fast.peak_speed_m_s < 5.0  # the joint limits slow it, the line stays
    assert mk.check_limits(fast.motion.curve, robot.limits().select(fast.motion.joints)).ok


@pytest.mark.realtime
def test_the_live_arm_moves_its_hand_along_a_line_and_to_a_place(tmp_path: Path) -> None:
    robot = mk.load_robot(ARM)
    description = description_of(robot)
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as arm:
        assert arm.goto(pose_deg=HOME_DEG).wait(20.0).outcome == "completed"
        begin = arm.state().positions_rad
        before_line = len(goal_writes(trace, robot))
        start = link_frames(description, dict(zip(robot.names, begin, strict=True)))["hand"][0, :3, 3]
        goal = start + np.array([0.0, 0.12, -0.06])
        report = arm.move_linear("hand", goal, 0.15, joints=ARM_JOINTS).wait(20.0)
        assert report.outcome == "completed", report
        after_line = len(goal_writes(trace, robot))
        place = arm.goto(link="hand", xyz_m=[0.2, -0.1, 0.2], joints=ARM_JOINTS, duration_s=1.0)
        assert place.wait(20.0).outcome == "completed"
        end = arm.state().positions_rad
    reached = link_frames(description, dict(zip(robot.names, end, strict=True)))["hand"][0, :3, 3]
    assert np.linalg.norm(reached - [0.2, -0.1, 0.2]) <= 1e-4
    writes = goal_writes(trace, robot)
    ticks = np.array([[w["values"][str(j.id)] for j in robot.joints] for w in writes], dtype=np.float64)
    q = np.array([j.from_ticks(ticks[:, k]) for k, j in enumerate(robot.joints)]).T
    on_line = q[before_line:after_line]  # the goals of the line (and a few at rest at its ends)
    assert len(on_line) > 50
    frames = link_frames(description, {n: on_line[:, k] for k, n in enumerate(robot.names)})["hand"]
    # on the wire, each goal is a tick (0.088 deg) from the curve: a fraction of a millimetre at the hand
    assert distance_to_segment(frames[:, :3, 3], start, goal).max() <= LINE_TOLERANCE_M + 1e-3
    assert judge(trace, log, robot) > 100


@pytest.mark.realtime
def test_the_head_looks_at_a_point_and_tracks_one_that_moves() -> None:
    robot = mk.load_robot(PAN_TILT)
    description = description_of(robot)

    def pointing(pose: np.ndarray, point: np.ndarray) -> float:
        frame = link_frames(description, dict(zip(robot.names, pose, strict=True)))["camera"][0]
        toward = (point - frame[:3, 3]) / np.linalg.norm(point - frame[:3, 3])
        return math.degrees(math.acos(min(1.0, float(frame[:3, 0] @ toward))))

    with connect(robot) as head:
        point = np.array([0.8, 0.4, 0.3])
        assert head.look_at(point, link="camera").wait(20.0).outcome == "completed"
        assert pointing(head.state().positions_rad, point) < 0.05
        with pytest.raises(mk.InputError, match="the URDF has no link 'head'"):
            head.look_at(point)
        for k in range(60):  # a point sweeping across, at 50 Hz
            head.track([1.0, -0.5 + k / 60, 0.2], link="camera")
            time.sleep(0.02)
        head.track([1.0, 0.5, 0.2], link="camera")
        time.sleep(1.0)
        assert pointing(head.state().positions_rad, np.array([1.0, 0.5, 0.2])) < 0.05


@pytest.mark.parametrize(("stall_s", "again_s"), [(0.0, 0.0), (0.06, 0.0), (0.2, 0.0), (0.06, 0.06)])
def test_a_straight_line_keeps_its_line_and_its_speed_through_a_gap(stall_s: float, again_s: float) -> None:
    """The live arm's loop (on a fake clock, tests/stepped.py) plays a line and the host stalls
    half-way along it: after the gap the servos stood where the last goal was, on the line, and
    the move back onto the motion left the line (0.28 mm for a 60 ms stall, 0.003 mm without)
    and went faster than asked. Now the motion is taken up along its own path from rest: every
    goal is as close to the line as the curve itself is, and no faster than asked; so too with
    a second stall while it is taken up."""
    robot = mk.load_robot(ARM)
    description = description_of(robot)
    stepped = SteppedRobot(ARM, 100.0)
    home = np.radians(HOME_DEG)
    stepped.send(Goto(1, home, None, "minjerk", False))
    stepped.cycles(300)
    present = dict(zip(robot.names, home, strict=True))
    start = link_frames(description, present)["hand"][0, :3, 3]
    goal = start + np.array([0.0, 0.12, -0.06])
    speed = 0.08
    line = straight_line(description, robot, present, "hand", goal, speed, robot.limits(), ARM_JOINTS)
    first = len(stepped.goals)
    stepped.send(Play(2, line.motion, 1, False))
    stepped.cycles(150)
    stepped.stall_s = stall_s
    stepped.cycles(8)
    stepped.stall_s = again_s
    stepped.cycles(400)
    stepped.close()
    said = dict(stepped.reports())
    assert said[2].outcome == "completed", said[2]
    t = np.array([g[0] for g in stepped.goals[first:]])
    q = np.array([g[1] for g in stepped.goals[first:]])
    x = link_frames(description, {n: q[:, k] for k, n in enumerate(robot.names)})["hand"][:, :3, 3]
    assert distance_to_segment(x, start, goal).max() <= line.deviation_m + 2e-6
    dt = np.diff(t)
    steady = dt < 0.015  # the goals a period apart (not across the gap, where the servos stood)
    assert (not steady.all()) == (stall_s > 0.0)
    fastest = float((np.linalg.norm(np.diff(x, axis=0), axis=1) / dt)[steady].max())
    assert fastest <= speed * 1.001, fastest
