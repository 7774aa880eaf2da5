"""Puppeteering: a second pan-tilt, its torque off, is posed by hand, and the first follows it
live within its own limits; the session is recorded as a motion file that loads back.

Here the leader is an emulated chain too, and the "hand" is this script telling the emulator to
put its joints somewhere (as ``hand ID DEG`` on its input does): with two real heads, give
``motionkit puppet`` (or this script's ``DynamixelBus``) the leader's port instead.

``python examples/07_puppeteering.py [take.toml]``.
"""

import math
import sys
import tempfile
import threading
import time
from pathlib import Path

import motionkit
from motionkit.emulator import Emulator

ROBOT = motionkit.shipped("pan-tilt/robot.toml")
robot = motionkit.load_robot(ROBOT)
take = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()) / "take.toml"

with Emulator(ROBOT) as leader, motionkit.DynamixelBus(robot, leader.port) as leader_bus:
    leader_bus.torque(False)  # a hand can pose it now

    def hand() -> None:  # the puppeteer's hand: three poses, half a second apart (servo ids 1 and 2)
        for pan, tilt in ((30.0, 10.0), (-25.0, -5.0), (0.0, 20.0)):
            time.sleep(0.5)
            leader.move_by_hand({1: pan, 2: tilt})

    with motionkit.connect(ROBOT) as follower, follower.record() as recording:
        posing = threading.Thread(target=hand)
        posing.start()
        report = motionkit.puppeteer(leader_bus, robot, follower, duration_s=2.5)
        posing.join()
        pose = ", ".join(
            f"{name} {math.degrees(q):.1f}" for name, q in zip(robot.names, follower.state().positions_rad, strict=True)
        )
    print(f"followed: {report.outcome}, {report.readings} readings of the leader; the follower ended at {pose} deg")
saved = recording.save(take)
print(f"recorded {take.name}: within limits {saved['ok']}")
