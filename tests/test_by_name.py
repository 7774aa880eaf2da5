"""Joints by name (DESIGN.md, invariant 9): a motion drives the joints it names, wherever its
columns stand, and the joints it does not name hold. Judged per servo id, by what the servos
were sent (the emulator's trace) and by what the servo model was told (the telemetry)."""

from __future__ import annotations

import io
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.bus.sim import SimBus
from motionkit.player import play
from motionkit.scheduler import FakeClock
from tests.judge import goal_writes
from tests.paths import HEXAPOD, PAN_TILT


def write_motion(folder: Path, robot: Path, joints: list[str], poses_deg: list[list[float]], name: str = "m") -> Path:
    """A quintic motion through ``poses_deg`` (one keyframe a second) of ``joints``, in that order."""
    lines = [
        "[motion]",
        f'name = "{name}"',
        f'robot = "{robot.as_posix()}"',
        'method = "quintic"',
        f"joints = [{', '.join(repr(j).replace(chr(39), chr(34)) for j in joints)}]",
    ]
    for k, pose in enumerate(poses_deg):
        lines += ["", "[[keyframe]]", f"t_s = {float(k)}", f"pose_deg = {pose}"]
    path = folder / f"{name}.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def degrees_by_id(trace: Path, robot: mk.profiles.robot.Robot) -> dict[int, np.ndarray]:
    """Every goal each servo was sent during playback, degrees, by servo id."""
    goals = goal_writes(trace, robot)
    return {
        j.id: np.degrees(j.from_ticks(np.array([g["values"][str(j.id)] for g in goals], dtype=np.float64)))  # type: ignore[index]
        for j in robot.joints
    }


def logged(log: str, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The telemetry's commanded column of each joint, degrees, by the joint's name."""
    lines = [r for r in log.splitlines() if r and not r.startswith("#")]
    header, rows = lines[0].split(","), [r.split(",") for r in lines[1:]]
    return {n: np.array([float(r[header.index(f"{n}_cmd_deg")]) for r in rows]) for n in names}


@pytest.mark.realtime
def test_play_sends_each_column_to_the_servo_it_names(tmp_path: Path) -> None:
    """The motion lists tilt first: tilt (servo 2) goes to 30 deg and back, pan (servo 1) stays."""
    motion = write_motion(tmp_path, PAN_TILT, ["tilt", "pan"], [[0.0, 0.0], [30.0, 0.0], [0.0, 0.0]])
    trace = tmp_path / "trace.jsonl"
    command = [sys.executable, "-m", "motionkit", "play", str(motion), "--rate", "100", "--trace", str(trace)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    sent = degrees_by_id(trace, mk.load_robot(PAN_TILT))
    assert sent[2].max() == pytest.approx(30.0, abs=0.1)  # tilt
    assert np.abs(sent[1]).max() <= 0.1  # pan, a tick at most


def test_the_player_on_the_servo_model_drives_the_named_joints(tmp_path: Path) -> None:
    """Through the library's player (which ``motionkit simulate`` runs): the telemetry's tilt
    column carries the sweep, the pan column holds."""
    motion = mk.load_motion(write_motion(tmp_path, PAN_TILT, ["tilt", "pan"], [[0.0, 0.0], [30.0, 0.0], [0.0, 0.0]]))
    clock = FakeClock()
    log = io.StringIO()
    with SimBus(motion.robot, clock=clock.now) as bus:
        report = play(motion, bus, rate_hz=100.0, clock=clock, log=log)
        final = bus.read_state().positions_rad
    assert report.outcome == "completed", report.message
    assert report.names == ("pan", "tilt")  # the bus's order, each named
    columns = logged(log.getvalue(), ("pan", "tilt"))
    assert columns["tilt"].max() == pytest.approx(30.0, abs=1e-3)
    assert np.abs(columns["pan"]).max() <= 1e-3
    np.testing.assert_allclose(np.degrees(final), [0.0, 0.0], atol=0.5)


def test_a_bare_curve_reaches_the_player_only_with_the_names_of_its_columns() -> None:
    """Limits without names cannot say which servo a column is: refused before anything moves."""
    robot = mk.load_robot(PAN_TILT)
    curve = mk.interpolate(np.array([0.0, 1.0]), np.radians([[0.0, 0.0], [10.0, 0.0]]), "quintic")
    unnamed = mk.JointLimits(
        **{
            k: getattr(robot.limits(), k)
            for k in ("min_rad", "max_rad", "max_velocity_rad_s", "max_acceleration_rad_s2")
        }
    )
    clock = FakeClock()
    with SimBus(robot, clock=clock.now) as bus, pytest.raises(mk.PlayError, match=r"names no joint of the robot"):
        play(curve, bus, unnamed, clock=clock)
    # named the other way round: the 10 deg go to tilt
    swapped = robot.limits(("tilt", "pan"))
    log = io.StringIO()
    with SimBus(robot, clock=clock.now) as bus:
        assert play(curve, bus, swapped, clock=clock, log=log).outcome == "completed"
    columns = logged(log.getvalue(), ("pan", "tilt"))
    assert columns["tilt"].max() == pytest.approx(10.0, abs=1e-3) and np.abs(columns["pan"]).max() <= 1e-3


@pytest.mark.realtime
def test_the_live_robot_refuses_a_curve_without_joint_names_and_plays_a_joint_curve() -> None:
    curve = mk.interpolate(np.array([0.0, 0.5]), np.radians([[0.0], [20.0]]), "quintic")
    with mk.connect(PAN_TILT, port="sim") as head:
        with pytest.raises(mk.InputError, match=r"a curve without joint names"):
            head.play(curve)
        report = head.play(mk.JointCurve(curve, ("tilt",))).wait(10.0)
        assert report.outcome == "completed", report
        np.testing.assert_allclose(np.degrees(head.state().positions_rad), [0.0, 20.0], atol=1e-6)


# ------------------------------------------------------------------------ partial motions
@pytest.mark.realtime
def test_a_motion_of_some_joints_plays_them_and_the_others_hold_where_they_are(tmp_path: Path) -> None:
    """Only tilt is named; pan rests at 20 deg on the emulated chain and stays there."""
    motion = write_motion(tmp_path, PAN_TILT, ["tilt"], [[0.0], [30.0], [0.0]])
    trace = tmp_path / "trace.jsonl"
    command = [sys.executable, "-m", "motionkit", "play", str(motion), "--rate", "100", "--trace", str(trace)]
    command.append("--start-deg=20,0")
    done = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    sent = degrees_by_id(trace, mk.load_robot(PAN_TILT))
    assert sent[2].max() == pytest.approx(30.0, abs=0.1)
    assert np.abs(sent[1] - 20.0).max() <= 0.1


def test_a_motion_of_one_joint_of_eighteen_plays_on_the_servo_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """One hexapod femur alone (a 20-joint humanoid's partial motion once exited 70 in
    ``simulate``): the other seventeen hold their neutral pose, and ``simulate`` exits 0."""
    from tests.clirun import run

    robot = mk.load_robot(HEXAPOD)
    femur = robot.names[1]
    motion = write_motion(tmp_path, HEXAPOD, [femur], [[0.0], [20.0], [0.0]])
    loaded = mk.load_motion(motion)
    clock = FakeClock()
    log = io.StringIO()
    with SimBus(robot, clock=clock.now) as bus:
        report = play(loaded, bus, rate_hz=100.0, clock=clock, log=log)
    assert report.outcome == "completed", report.message
    columns = logged(log.getvalue(), robot.names)
    assert columns[femur].max() == pytest.approx(20.0, abs=1e-3)
    for name, neutral in zip(robot.names, np.degrees(robot.neutral_rad), strict=True):
        if name != femur:
            assert np.abs(columns[name] - neutral).max() <= 0.1, name  # a tick
    code, _, err = run(capsys, "simulate", str(motion))
    assert code == 0, err


def test_check_says_which_joints_a_motion_leaves_alone(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tests.clirun import run

    motion = write_motion(tmp_path, PAN_TILT, ["tilt"], [[0.0], [30.0], [0.0]])
    code, out, err = run(capsys, "check", str(motion))
    assert code == 0, err
    assert "holds pan (the motion does not name it)" in out + err


def test_a_joint_curve_checks_its_names() -> None:
    curve = mk.interpolate(np.array([0.0, 1.0]), np.zeros((2, 2)), "linear")
    with pytest.raises(mk.InputError, match=r"2 joint names for a curve of 2 joints, got 1"):
        mk.JointCurve(curve, ("pan",))
    with pytest.raises(mk.InputError, match=r"joint 'pan' is named twice"):
        mk.JointCurve(curve, ("pan", "pan"))
    placed = mk.JointCurve(curve, ("tilt", "pan")).on(("pan", "roll", "tilt"), np.radians([1.0, 2.0, 3.0]))
    assert placed.joints == 3
    np.testing.assert_allclose(placed(0.5)[0], [0.0, math.radians(2.0), 0.0])
    with pytest.raises(mk.InputError, match=r"joint 'tilt' is not one of pan, roll"):
        mk.JointCurve(curve, ("tilt", "pan")).on(("pan", "roll"), np.zeros(2))


# ------------------------------------------------------------------------ sequences
def write_sequence(folder: Path, robot: Path, parts: list[Path]) -> Path:
    lines = ["[motion]", 'name = "seq"', f'robot = "{robot.as_posix()}"']
    for part in parts:
        lines += ["", "[[sequence]]", f'motion = "{part.name}"']
    path = folder / "seq.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_a_sequence_of_parts_naming_other_joints_moves_each_joint_by_name(tmp_path: Path) -> None:
    """Part one moves tilt alone, part two names pan then tilt: the sequence drives both, and
    each part's columns land on the joints they name. Tilt, not named by part two's first
    column, is never mistaken for pan; pan holds where part two starts it until then."""
    first = write_motion(tmp_path, PAN_TILT, ["tilt"], [[0.0], [30.0], [10.0]], name="nod")
    second = write_motion(tmp_path, PAN_TILT, ["pan", "tilt"], [[-15.0, 10.0], [40.0, 10.0]], name="pan")
    sequence = mk.load_motion(write_sequence(tmp_path, PAN_TILT, [first, second]))
    assert set(sequence.joints) == {"pan", "tilt"}
    curve = sequence.named()
    times = np.linspace(curve.curve.start_s, curve.curve.end_s, 2001)
    samples = np.degrees(curve.curve(times))
    pan, tilt = samples[:, curve.joints.index("pan")], samples[:, curve.joints.index("tilt")]
    nod = mk.load_motion(first).curve()
    nodding = times <= nod.end_s
    np.testing.assert_allclose(tilt[nodding], np.degrees(nod(times[nodding])[:, 0]), atol=1e-9)
    assert np.abs(pan[nodding] + 15.0).max() <= 1e-9  # held where the first part naming it starts it
    assert pan.max() == pytest.approx(40.0, abs=1e-6) and tilt[-1] == pytest.approx(10.0, abs=1e-9)
    assert mk.check_limits(curve.curve, sequence.limits).ok
    clock = FakeClock()
    log = io.StringIO()
    with SimBus(sequence.robot, clock=clock.now) as bus:
        report = play(sequence, bus, rate_hz=100.0, clock=clock, log=log)
    assert report.outcome == "completed", report.message
    columns = logged(log.getvalue(), ("pan", "tilt"))
    assert columns["tilt"].max() == pytest.approx(tilt.max(), abs=1e-3)
    assert columns["pan"].max() == pytest.approx(40.0, abs=1e-3)
