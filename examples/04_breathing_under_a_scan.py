"""A pan-tilt head scans the room while it breathes: a slow sine on the tilt, layered on the
scan, and then the same scan mirrored (looking the other way first). The composition is exact,
so it is proven within the head's limits before it plays.

Runs on the built-in emulated chain: ``python examples/04_breathing_under_a_scan.py [PORT]``.
"""

import math
import sys

import motionkit
from motionkit import compose

ROBOT = motionkit.shipped("pan-tilt/robot.toml")
port = sys.argv[1] if len(sys.argv) > 1 else None

scan = motionkit.load_motion(motionkit.shipped("pan-tilt/scan.toml"))  # an 8 s figure-of-eight loop
breath = compose.oscillator(["tilt"], math.radians(2.0), period_s=4.0)  # two breaths a scan
breathing = compose.add(scan, breath)
proof = motionkit.check_limits(breathing.curve, scan.limits.select(breathing.joints))
print(f"scan with breathing: within limits {proof.ok}, tilt at most {math.degrees(proof.max_position_rad[1]):.1f} deg")

# robot.toml declares how the head mirrors: the pan flips to the other side, the tilt does not
looking_left = compose.mirror(scan, scan.robot.mirroring())

with motionkit.connect(ROBOT, port) as head:
    first = head.play(breathing, speed=2.0)  # one loop, twice as fast
    second = head.play(looking_left, speed=2.0, queue=True)
    print(f"breathing scan: {first.wait().outcome}; mirrored scan: {second.wait().outcome}")
