"""The Bioloid GP humanoid lifts its left foot 3 cm, level, keeping its right foot planted: the
left leg solved by inverse kinematics (a place for the foot), the right leg held as it stands.

The place is a Cartesian keyframe of a motion built here and written as a file; it loads,
checks and plays like any other. Runs on the built-in emulated chain:
``python examples/10_lift_a_foot.py [PORT]``.
"""

import math
import sys
import tempfile
from pathlib import Path

import numpy as np

import motionkit
from motionkit.kinematics import link_frames, load_urdf

ROBOT = motionkit.shipped("bioloid-gp/robot.toml")
port = sys.argv[1] if len(sys.argv) > 1 else None
robot = motionkit.load_robot(ROBOT)
urdf = load_urdf(robot.urdf)
LEGS = [n for n in robot.names if n[2:] in ("hip", "thigh", "shin", "heel", "foot")]
STAND = {"l_thigh": 0.3, "r_thigh": -0.3, "l_shin": -0.6, "r_shin": 0.6, "l_heel": 0.3, "r_heel": -0.3}

frames = link_frames(urdf, STAND)
foot = frames["l_foot"][0]
lifted = foot[:3, 3] + [0.0, 0.0, 0.03]
r = foot[:3, :3]
rpy = [math.atan2(r[2, 1], r[2, 2]), -math.asin(r[2, 0]), math.atan2(r[1, 0], r[0, 0])]  # level, as it stood
stand = ", ".join(f"{n} = {math.degrees(STAND.get(n, 0.0))!r}" for n in LEGS)
right = ", ".join(f"{n} = {math.degrees(STAND.get(n, 0.0))!r}" for n in LEGS if n.startswith("r_"))
lines = ["[motion]", 'name = "lift-left-foot"', f"robot = {str(ROBOT)!r}".replace("'", '"'), 'method = "quintic"']
lines.append("joints = [" + ", ".join(f'"{n}"' for n in LEGS) + "]")
for t, key in ((0.0, f"pose_deg = {{ {stand} }}"), (1.5, None), (3.0, f"pose_deg = {{ {stand} }}")):
    lines += ["", "[[keyframe]]", f"t_s = {t}", "velocity_deg_s = 0.0", "acceleration_deg_s2 = 0.0"]
    if key is None:
        lines += ['link = "l_foot"', f"xyz_m = {lifted.tolist()}", f"rpy_deg = {np.degrees(rpy).tolist()}"]
        lines.append(f"pose_deg = {{ {right} }}")
    else:
        lines.append(key)

with tempfile.TemporaryDirectory() as folder:
    path = Path(folder) / "lift-left-foot.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    motion = motionkit.load_motion(path)
    up = link_frames(urdf, dict(zip(motion.joints, motion.poses_rad[1], strict=True)))
    print(
        f"left foot up {(up['l_foot'][0, 2, 3] - foot[2, 3]) * 1e3:.1f} mm, "
        f"right foot moved {np.abs(up['r_foot'][0] - frames['r_foot'][0]).max() * 1e3:.3f} mm"
    )
    with motionkit.connect(ROBOT, port) as gp:
        gp.goto(pose_deg={n: math.degrees(STAND.get(n, 0.0)) for n in LEGS}).wait()
        print("lifted and put down:", gp.play(motion).wait().outcome)
