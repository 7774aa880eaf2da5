"""The Bioloid GP kicks with its right foot, then with its left: the stock right kick (from the
GP's own RoboPlus file, retimed to its limits) mirrored by the pairs its robot.toml declares
(which angles change sign across is the URDF's to say; the tests check it). The mirrored kick is
exact, and proven within the limits before it plays.

Runs on the built-in emulated chain (16 AX-12A on Protocol 1.0): ``python examples/05_mirrored_kick.py [PORT]``.
"""

import sys

import motionkit
from motionkit import compose

ROBOT = motionkit.shipped("bioloid-gp/robot.toml")
port = sys.argv[1] if len(sys.argv) > 1 else None

right = motionkit.load_motion(motionkit.shipped("bioloid-gp/032-r-f-kick-retimed.toml"))
left = compose.mirror(right, right.robot.mirroring())
proof = motionkit.check_limits(left.curve, right.limits.select(left.joints))
print(f"the left kick ({left.curve.duration_s:.2f} s): within limits {proof.ok}")

with motionkit.connect(ROBOT, port) as gp:
    first = gp.play(right)
    second = gp.play(left, queue=True)  # from where the right kick ends
    print(f"right kick: {first.wait().outcome}; left kick: {second.wait().outcome}")
