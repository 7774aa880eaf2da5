"""The live robot: motionkit.connect, judged by what the emulated chain received (its trace)."""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.live import connect
from tests.judge import goal_writes, judge
from tests.paths import HEXAPOD, PAN_TILT, ROOT


def goals_on_the_wire(trace: Path, robot: mk.profiles.robot.Robot) -> tuple[np.ndarray, np.ndarray]:
    """Every Goal Position sync write after torque came on: arrival times (s) and joint angles (rad)."""
    goals = goal_writes(trace)
    ticks = np.array([[g["values"][str(j.id)] for j in robot.joints] for g in goals], dtype=np.float64)  # type: ignore[index]
    angles = np.array([j.from_ticks(ticks[:, k]) for k, j in enumerate(robot.joints)]).T
    return np.array([g["t_s"] for g in goals], dtype=np.float64), angles


@pytest.mark.realtime
def test_a_goto_replaced_mid_motion_blends_and_the_first_says_replaced(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        first = head.goto(pose_deg={"pan": 60.0}, duration_s=1.0)
        while head.state().velocities_rad_s[0] < math.radians(60):  # well under way
            time.sleep(0.01)
        second = head.goto(pose_deg={"pan": -40.0, "tilt": 20.0})
        done = second.wait(10.0)
        assert first.wait(1.0).outcome == "replaced"
        assert done.outcome == "completed", done
        np.testing.assert_allclose(np.degrees(head.state().positions_rad), [-40.0, 20.0], atol=0.01)
    assert judge(trace, log, robot) > 50
    assert head.report.outcome == "stopped" and head.report.message == "closed by the script"


@pytest.mark.realtime
def test_set_target_at_50_hz_follows_a_moving_target(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        for k in range(100):  # 2 s of a target circling at 0.5 Hz, sent at 50 Hz
            phase = 2 * math.pi * 0.5 * k / 50
            head.set_target(pose_deg=[30 * math.cos(phase), 15 * math.sin(phase)])
            time.sleep(0.02)
        head.stop()
        measured = head.state().measured_positions_rad
    _, q = goals_on_the_wire(trace, robot)
    judge(trace, log, robot)
    swept = np.degrees(q.max(axis=0) - q.min(axis=0))
    assert swept[0] > 40 and swept[1] > 20  # it followed the circle, not stood still
    assert np.all(np.isfinite(measured))


@pytest.mark.realtime
def test_play_then_an_immediate_play_of_another_motion(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(HEXAPOD)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as hexapod:
        tripod = hexapod.play(ROOT / "profiles" / "hexapod" / "tripod.toml", loops=None)
        time.sleep(1.5)
        ripple = hexapod.play(ROOT / "profiles" / "hexapod" / "ripple.toml", loops=1)
        report = ripple.wait(30.0)
        assert tripod.wait(1.0).outcome == "replaced"
        assert report.outcome == "completed", report
    assert judge(trace, log, robot) > 100


@pytest.mark.realtime
def test_cancel_mid_move_stops_smoothly_and_holds(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        move = head.goto(pose_deg={"pan": 80.0, "tilt": -40.0}, duration_s=2.0, ease="linear")
        while head.state().velocities_rad_s[0] < math.radians(30):
            time.sleep(0.01)
        move.cancel()
        report = move.wait(10.0)
        assert report.outcome == "cancelled", report
        held = head.state()
        assert np.abs(held.velocities_rad_s).max() < 1e-9
        assert 0.0 < math.degrees(held.positions_rad[0]) < 80.0  # stopped on the way, not at the target
    assert judge(trace, log, robot) > 10


@pytest.mark.realtime
def test_a_target_outside_the_limits_and_bad_arguments_are_refused_before_anything_moves() -> None:
    with connect(PAN_TILT, port="sim") as head:
        with pytest.raises(
            mk.LimitError, match=r"the target of joint tilt, 60.00 deg, is outside its limits -45.0..45.0 deg"
        ):
            head.goto(pose_deg={"tilt": 60.0})
        with pytest.raises(mk.LimitError, match=r"no joint 'roll'; the joints are pan, tilt"):
            head.goto(pose_deg={"roll": 1.0})
        with pytest.raises(mk.LimitError, match=r"unknown ease 'bounce'"):
            head.goto(pose_deg={"pan": 1.0}, duration_s=1.0, ease="bounce")
        assert head.goto(pose_deg={"pan": 10.0}).wait(10.0).outcome == "completed"


@pytest.mark.realtime
@pytest.mark.parametrize("ease", ["minjerk", "linear", "ease-in-out", "cartoon"])
def test_every_ease_arrives_on_the_servo_model_in_real_time(ease: str) -> None:
    with connect(PAN_TILT, port="sim") as head:
        report = head.goto(pose_deg=[30.0, -10.0], duration_s=0.6, ease=ease).wait(10.0)
        assert report.outcome == "completed", report
        assert report.duration_s >= 0.6 - 0.02
        state = head.state()
    np.testing.assert_allclose(np.degrees(state.positions_rad), [30.0, -10.0], atol=0.01)
    assert np.all(np.abs(np.degrees(state.measured_positions_rad) - [30.0, -10.0]) < 3.0)  # the model followed


@pytest.mark.realtime
def test_a_busy_script_thread_does_not_hold_the_loop_up(tmp_path: Path) -> None:
    """The script's thread holds the interpreter's lock in long stretches (a sum over a big
    range is one C call); the loop, in its own process, goes on sending goals all the while.
    Judged by the emulator's trace: no pause in the goals near as long as one stretch."""
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(HEXAPOD)
    stretches: list[float] = []

    def busy() -> None:
        for _ in range(3):
            began = time.monotonic()
            sum(range(20_000_000))
            stretches.append(time.monotonic() - began)

    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as hexapod:
        hexapod.play(ROOT / "profiles" / "hexapod" / "tripod.toml", loops=None)
        time.sleep(0.5)
        worker = threading.Thread(target=busy)
        worker.start()
        worker.join()
    t, _ = goals_on_the_wire(trace, robot)
    longest = float(np.diff(t).max())
    assert min(stretches) > 0.2  # each stretch held the lock that long
    assert longest < 0.5 * min(stretches), (longest, stretches)
    assert judge(trace, log, robot) > 100


@pytest.mark.realtime
def test_bench_live_prints_the_idle_the_busy_and_the_in_thread_runs() -> None:
    from typer.testing import CliRunner

    from motionkit.cli import app

    result = CliRunner().invoke(app, ["bench", "live", "--seconds", "1"])
    assert result.exit_code == 0, result.output
    rows = [line for line in result.stdout.splitlines() if line.startswith(("live,", "in a thread"))]
    assert [r[:26].strip() for r in rows] == ["live, script idle", "live, script busy", "in a thread, script busy"]
    for row in rows:
        cycles, missed = (int(v) for v in row[26:].split()[1:3])
        assert cycles > 100 and missed >= 0  # each ran, and counted what it missed


@pytest.mark.realtime
def test_a_servo_fault_ends_in_the_smooth_stop_and_is_raised_from_the_next_wait(tmp_path: Path) -> None:
    """An overload on servo 1 (pan) 1 s into the session: the loop stops the chain smoothly, and
    the script hears of it as the ServoError it is, from wait() and from any later call."""
    from motionkit.errors import ServoError

    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace), "--hardware-error", "1:0x20@1"], log=log) as head:
        scan = head.play(ROOT / "profiles" / "pan-tilt" / "scan.toml", loops=None)
        with pytest.raises(ServoError, match=r"joint pan: overload error"):
            scan.wait(30.0)
        with pytest.raises(ServoError):
            head.goto(pose_deg={"pan": 0.0})
    assert head.report.outcome == "fault"
    judge(trace, log, robot)
