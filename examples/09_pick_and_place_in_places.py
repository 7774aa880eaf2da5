"""The arm's pick-and-place told in places (profiles/arm/pick-and-place-xyz.toml: where the hand
goes, resolved into joint angles when the file loads), then the hand drawn along a straight line
in space and sent to a place.

Runs on the built-in emulated chain: ``python examples/09_pick_and_place_in_places.py [PORT]``.
"""

import sys

import numpy as np

import motionkit
from motionkit.kinematics import link_frames, load_urdf

ROBOT = motionkit.shipped("arm/robot.toml")
ARM = ("base_yaw", "shoulder", "elbow", "wrist_pitch", "wrist_roll")  # the gripper is not for placing
port = sys.argv[1] if len(sys.argv) > 1 else None
urdf = load_urdf(motionkit.shipped("arm/arm.urdf"))


def hand(arm: motionkit.LiveRobot) -> np.ndarray:
    return link_frames(urdf, dict(zip(arm.names, arm.state().positions_rad, strict=True)))["hand"][0, :3, 3]


with motionkit.connect(ROBOT, port) as arm:
    print("pick and place:", arm.play(motionkit.shipped("arm/pick-and-place-xyz.toml")).wait().outcome)
    start = hand(arm)
    goal = start + np.array([0.0, 0.1, -0.08])
    report = arm.move_linear("hand", goal, speed_m_s=0.1, joints=ARM).wait()
    line = arm.last_line
    print(
        f"a straight line of {np.linalg.norm(goal - start) * 1e3:.0f} mm: {report.outcome}, "
        f"within {line.deviation_m * 1e3:.3f} mm of it, at {line.peak_speed_m_s:.3f} m/s at most"
    )
    arm.goto(link="hand", xyz_m=[0.2, -0.1, 0.2], joints=ARM, duration_s=1.5).wait()
    print(f"hand at {np.round(hand(arm) * 1e3, 1).tolist()} mm")
