"""A hexapod stands up, walks three tripod strides and sits down, each part blended into the next.

Runs on the built-in emulated chain: ``python examples/02_hexapod_stand_walk_sit.py [PORT]``.
"""

import sys

import motionkit

PROFILES = motionkit.shipped("hexapod")  # the hexapod shipped with motionkit
port = sys.argv[1] if len(sys.argv) > 1 else None

with motionkit.connect(PROFILES / "robot.toml", port) as hexapod:
    # queued moves run one after another; each blends in from where the one before ends
    hexapod.play(PROFILES / "stand-up.toml")
    hexapod.play(PROFILES / "tripod.toml", loops=3, queue=True)
    sit = hexapod.play(PROFILES / "sit-down.toml", queue=True)
    report = sit.wait()
    print(f"sat down: {report.outcome} ({report.duration_s:.2f} s for the sit itself)")
print(hexapod.report.stats.summary())
