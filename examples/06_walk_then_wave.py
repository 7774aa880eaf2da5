"""The hexapod walks two strides and, without stopping, waves: its front-left leg lifts and
swings while the other five stand. The walk fades into the wave over 0.8 s (a
crossfade: C2 at both seams), the wave is a lift and a swing layered over a standing pose, and
the whole is proven within the limits before it plays.

Runs on the built-in emulated chain: ``python examples/06_walk_then_wave.py [PORT]``.
"""

import math
import sys

import numpy as np

import motionkit
from motionkit import compose

ROBOT = motionkit.shipped("hexapod/robot.toml")
port = sys.argv[1] if len(sys.argv) > 1 else None

tripod = motionkit.load_motion(motionkit.shipped("hexapod/tripod.toml"))
names = tripod.joints
walk = motionkit.JointCurve(tripod.curve().unrolled(2), names)  # two strides, as one open motion

# the wave: standing where the walk began, for 3 s, the front-left femur lifted 40 deg and back
stand = tripod.curve()(tripod.curve().start_s)[0]
standing = motionkit.JointCurve(motionkit.PiecewisePolynomial(np.array([0.0, 3.0]), stand[None, None, :]), names)
t = [0.0, 0.8, 2.2, 3.0]
lift = motionkit.JointCurve(
    motionkit.interpolate(t, np.radians([[0.0], [40.0], [40.0], [0.0]]), "quintic"), ("femur_lf",)
)
swing = compose.oscillator(["coxa_lf"], math.radians(15.0), period_s=1.0)
swings = motionkit.JointCurve(swing.curve.unrolled(2), swing.joints)  # two swings of the coxa
wave = compose.compose(
    standing,
    [
        compose.Layer(lift, "add", name="lift"),
        compose.Layer(swings, "override", offset_s=0.5, fade_in_s=0.4, fade_out_s=0.4, name="swing"),
    ],
)
walk_and_wave = compose.crossfade(walk, wave, overlap_s=0.8)
proof = motionkit.check_limits(walk_and_wave.curve, tripod.limits)
print(f"walk, then wave ({walk_and_wave.curve.duration_s:.2f} s): within limits {proof.ok}")

with motionkit.connect(ROBOT, port) as hexapod:
    print(f"walked and waved: {hexapod.play(walk_and_wave).wait().outcome}")
