"""A pan-tilt head follows a target that moves (a face tracker's output, say) with set_target.

Each call retargets the move generator from the present commanded state: the head never jumps
and never exceeds its limits, however the target moves. Runs on the built-in emulated chain:
``python examples/03_follow_a_moving_target.py [PORT]``.
"""

import math
import sys
import time

import motionkit

ROBOT = motionkit.shipped("pan-tilt/robot.toml")
port = sys.argv[1] if len(sys.argv) > 1 else None

with motionkit.connect(ROBOT, port) as head:
    lag = []
    for k in range(150):  # 3 s of a target tracing a figure of eight, seen at 50 Hz
        t = k / 50
        target = [math.radians(40 * math.sin(1.5 * t)), math.radians(15 * math.sin(3.0 * t))]
        head.set_target(target)
        time.sleep(1 / 50)
        lag.append(abs(head.state().positions_rad[0] - target[0]))
    head.stop()
    print(f"followed for 3 s; pan behind the target by {math.degrees(max(lag)):.1f} deg at most")
