"""A pan-tilt head looks at things: points in the room, in metres, instead of angles.

``look_at`` solves the pan and tilt that point the camera's axis at a point (inverse kinematics
on the head's URDF), then moves there within the limits; ``track`` does it for a point that
moves, at a tracker's rate. Runs on the built-in emulated chain:
``python examples/08_look_at_things.py [PORT]``.
"""

import math
import sys
import time

import numpy as np

import motionkit
from motionkit.kinematics import link_frames, load_urdf

ROBOT = motionkit.shipped("pan-tilt/robot.toml")
port = sys.argv[1] if len(sys.argv) > 1 else None
head_urdf = load_urdf(motionkit.shipped("pan-tilt/pan-tilt.urdf"))


def off_by_deg(pose: np.ndarray, point: list[float]) -> float:
    """How far the camera's axis points from ``point``, degrees."""
    frame = link_frames(head_urdf, {"pan": pose[0], "tilt": pose[1]})["camera"][0]
    toward = np.subtract(point, frame[:3, 3])
    return math.degrees(math.acos(min(1.0, float(frame[:3, 0] @ toward / np.linalg.norm(toward)))))


with motionkit.connect(ROBOT, port) as head:
    for name, point in (("the door", [1.5, 0.8, 0.4]), ("the desk", [0.8, -0.5, -0.2])):
        report = head.look_at(point, link="camera", duration_s=1.0).wait()
        print(f"looked at {name}: {report.outcome}, {off_by_deg(head.state().positions_rad, point):.3f} deg off")
    for k in range(100):  # a ball rolling across the floor, seen at 50 Hz
        head.track([1.2, -0.8 + 1.6 * k / 100, -0.3], link="camera")
        time.sleep(1 / 50)
    head.track([1.2, 0.8, -0.3], link="camera")
    time.sleep(1.0)
    print(f"followed the ball; {off_by_deg(head.state().positions_rad, [1.2, 0.8, -0.3]):.3f} deg off at its stop")
