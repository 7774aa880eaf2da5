"""Leader-follower puppeteering: an emulated leader chain posed by hand (``hand ID DEG``) drives
an emulated follower through the real SDK, judged by the follower's goals on the wire."""

from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.bus.dynamixel import DynamixelBus
from motionkit.emulator import Emulator
from motionkit.live import connect
from motionkit.puppet import shared_joints
from tests.clirun import invoke
from tests.judge import judge
from tests.paths import HEXAPOD, PAN_TILT
from tests.test_live import goals_on_the_wire


def followed_to(log: Path, pose_deg: list[float], within_s: float) -> bool:
    """Whether the follower's last commanded goal (its log, written as it plays) reaches
    ``pose_deg`` (to a tick of the leader's reading) within ``within_s``."""
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        rows = [r for r in log.read_text(encoding="utf-8").splitlines() if r and r[0].isdigit()] if log.exists() else []
        if rows and np.allclose([float(v) for v in rows[-1].split(",")[3:5]], pose_deg, atol=0.1):  # to a tick
            return True
        time.sleep(0.05)
    return False


@pytest.mark.realtime
def test_motionkit_puppet_follows_a_leader_posed_by_hand_within_the_limits_and_records(tmp_path: Path) -> None:
    """The leader's pan swung to 30 deg, then past the follower's range (-100: held at -90): the
    follower's goals keep every limit on the way, end where the leader is (at the edge), and the
    recorded session loads back, checks and plays."""
    trace, log, take = tmp_path / "trace.jsonl", tmp_path / "follower.csv", tmp_path / "take.toml"
    robot = mk.load_robot(PAN_TILT)
    command = [sys.executable, "-m", "motionkit", "puppet", str(PAN_TILT), "--duration", "3.5"]
    command += ["--record", str(take), "--log", str(log), "--trace", str(trace)]
    with Emulator(PAN_TILT) as leader:
        process = subprocess.Popen(
            [*command, "--leader", leader.port], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        assert process.stderr is not None
        first = process.stderr.readline()
        assert first.startswith(f"following the leader at {leader.port}"), first
        assert leader.move_by_hand({1: 30.0, 2: -10.0}) == []  # its torque is off: it gives
        assert followed_to(log, [30.0, -10.0], within_s=20.0)
        assert leader.move_by_hand({1: -100.0, 2: 15.0}) == []
        out, err = process.communicate(timeout=60)
    assert process.returncode == 0, err
    assert "completed: the session ran its time" in out
    assert "pan: the leader went 10.0 deg past the follower's range; held at its edge" in out
    _, q = goals_on_the_wire(trace, robot)
    assert judge(trace, log, robot) > 100
    assert np.any(np.all(np.abs(np.degrees(q) - [30.0, -10.0]) < 0.1, axis=1))  # on the wire too
    np.testing.assert_allclose(np.degrees(q[-1]), [-90.0, 15.0], atol=0.1)  # to the edge of its range
    motion = mk.load_motion(take)
    assert mk.check_limits(motion.curve(), motion.limits).ok
    replay = invoke(["simulate", str(take)])
    assert replay.exit_code == 0, replay.output


@pytest.mark.realtime
def test_puppeteer_from_python_drives_the_servo_model_by_joint_name() -> None:
    """From Python: an emulated leader, held at a pose by hand, drives the servo model in real
    time; a leader that shares no joint name with the follower is refused."""
    follower_file = PAN_TILT
    leader_robot = mk.load_robot(HEXAPOD)
    with pytest.raises(mk.InputError, match="share no joint name: nothing to follow"):
        shared_joints(leader_robot, mk.load_robot(follower_file))
    with (
        Emulator(PAN_TILT) as leader,
        DynamixelBus(mk.load_robot(PAN_TILT), leader.port) as bus,
        connect(follower_file, "sim") as follower,
    ):
        bus.torque(False)
        leader.move_by_hand({1: -20.0, 2: 12.0})
        report = mk.puppeteer(bus, mk.load_robot(PAN_TILT), follower, rate_hz=40.0, duration_s=1.5)
        pose = np.degrees(follower.state().positions_rad)
    assert report.outcome == "completed" and report.readings > 20, report
    np.testing.assert_allclose(pose, [-20.0, 12.0], atol=0.1)
    assert math.degrees(report.worst_lag_rad) > 10.0  # the hand's pose was a jump; the follower moved to it


def test_bad_puppet_arguments_exit_2_with_what_is_wrong(tmp_path: Path) -> None:
    cases = [
        (["puppet", str(PAN_TILT), "--leader", "/dev/null", "--record", str(tmp_path / "take.txt")], "ends in .toml"),
        (["puppet", str(PAN_TILT), "--leader", "/dev/null", "--leader-robot", str(HEXAPOD)], "share no joint name"),
        (["puppet", str(PAN_TILT), "--leader", "/dev/null", "--rate", "0"], "outside 1 <= x <= 1000 Hz"),
    ]
    for args, words in cases:
        result = invoke(args)
        assert result.exit_code == 2 and words in result.output, (args, result.output)
