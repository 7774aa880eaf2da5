"""A pan-tilt head looks around, with easing, and changes its mind halfway through a look.

Runs on the built-in emulated chain (no servos needed): ``python examples/01_pan_tilt_look_around.py``.
Give a serial port as the first argument to run it on a real head.
"""

import sys
import time

import motionkit

ROBOT = motionkit.shipped("pan-tilt/robot.toml")  # or the robot.toml of your own pan-tilt
port = sys.argv[1] if len(sys.argv) > 1 else None

with motionkit.connect(ROBOT, port) as head:
    # each look is eased; goto returns at once, wait() when the script needs the look done
    head.goto(pose_deg={"pan": 45.0, "tilt": 10.0}, duration_s=1.0, ease="minjerk").wait()
    head.goto(pose_deg={"pan": -45.0}, duration_s=1.2, ease="ease-in-out").wait()  # tilt keeps 10

    # halfway through a slow look to the right, something catches the eye on the left
    slow = head.goto(pose_deg={"pan": 60.0, "tilt": -20.0}, duration_s=3.0, ease="linear")
    time.sleep(1.0)
    glance = head.goto(pose_deg={"pan": -70.0, "tilt": 25.0})  # as fast as the limits allow
    print("the slow look:", slow.wait().outcome)  # replaced: the glance took over mid-move
    print("the glance:", glance.wait().outcome, f"after {glance.wait().duration_s:.2f} s")

    # a cartoon double take: back a little first, past the target, then settle
    take = head.goto(pose_deg={"pan": 0.0, "tilt": 0.0}, duration_s=1.0, ease="cartoon").wait()
    print("the double take:", take.outcome, take.note or "(as asked)")
    state = head.state()
    print(f"now at pan {state.positions_rad[0]:.3f} rad, tilt {state.positions_rad[1]:.3f} rad")
