"""Teach mode: captures, undo and times; and `motionkit record` end to end, on the emulated chain
posed by hand through the emulator, the file read back by the real loader."""

from __future__ import annotations

import json
import math
import os
import select
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.emulator import Emulator
from motionkit.record import Recording
from tests.paths import PAN_TILT
from tests.registers import X


def test_captures_undo_and_times_by_spacing_or_by_press() -> None:
    robot = mk.load_robot(PAN_TILT)
    spaced, pressed = Recording(robot, 0.5), Recording(robot, None)
    for rec in (spaced, pressed):
        for at, pose in ((10.0, [0.1, 0.2]), (11.5, [0.3, -0.1]), (14.0, [0.0, 0.0])):
            assert rec.capture(np.array(pose), at) is None
    assert spaced.times_s == [0.0, 0.5, 1.0]
    assert pressed.times_s == [0.0, 1.5, 4.0]
    assert spaced.undo() and spaced.times_s == [0.0, 0.5]
    np.testing.assert_array_equal(spaced.poses_rad[-1], [0.3, -0.1])
    assert spaced.undo() and spaced.undo() and not spaced.undo()


def test_a_pose_outside_the_limits_is_not_captured_and_says_which_joint() -> None:
    rec = Recording(mk.load_robot(PAN_TILT))
    refused = rec.capture(np.radians([10.0, 60.0]), 0.0)
    assert refused == "not captured: joint tilt is at 60.0 deg, outside its limits -45..45; move it back inside"
    assert rec.poses_rad == []


def test_the_motion_text_reads_back_exactly(tmp_path: Path) -> None:
    rec = Recording(mk.load_robot(PAN_TILT), 0.8)
    poses = np.radians([[0.0, 0.0], [30.0, 10.0], [-20.0, -15.0]])
    for k, pose in enumerate(poses):
        rec.capture(pose, float(k))
    out = tmp_path / "look.toml"
    out.write_text(rec.motion_text("look", os.path.relpath(PAN_TILT, tmp_path), "quintic", 2.4).render())
    motion = mk.load_motion(out)
    assert motion.loop and motion.method == "quintic"
    curve = motion.curve()
    np.testing.assert_allclose(curve([0.0, 0.8, 1.6]), poses, atol=1e-12)
    np.testing.assert_allclose(curve([2.4]), poses[:1], atol=1e-12)  # the loop closes on the first pose


# --------------------------------------------------------------------------- end to end
class Recorder:
    """`motionkit record` in a subprocess, driven line by line as a person at the keyboard."""

    def __init__(self, *args: str) -> None:
        command = [sys.executable, "-m", "motionkit", "record", *args]
        self.process = subprocess.Popen(
            command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, bufsize=0
        )
        self.buffer = b""
        self.said: list[str] = []

    def expect(self, fragment: str, timeout_s: float = 30.0) -> str:
        """Lines until one holds ``fragment`` (bounded: a stuck recorder fails the test)."""
        assert self.process.stdout is not None
        deadline = time.monotonic() + timeout_s
        while True:
            while b"\n" in self.buffer:
                raw, _, self.buffer = self.buffer.partition(b"\n")
                line = raw.decode()
                self.said.append(line)
                if fragment in line:
                    return line
            ready, _, _ = select.select([self.process.stdout], [], [], max(0.0, deadline - time.monotonic()))
            chunk = os.read(self.process.stdout.fileno(), 4096) if ready else b""
            if not chunk:
                raise AssertionError(f"no line with {fragment!r}; it said: {self.said}")
            self.buffer += chunk

    def send(self, line: str) -> None:
        assert self.process.stdin is not None
        self.process.stdin.write(line.encode() + b"\n")

    def finish(self) -> tuple[int, str, str]:
        out, err = self.process.communicate(timeout=60)
        return self.process.returncode, "\n".join(self.said) + self.buffer.decode() + out.decode(), err.decode()


def ticks_of(robot: mk.Robot, degrees: list[float]) -> list[float]:
    """Where the emulated servos land, in degrees: on a whole tick of their encoder."""
    return [
        math.degrees(float(j.from_ticks(j.to_ticks(math.radians(d)))))
        for j, d in zip(robot.joints, degrees, strict=True)
    ]


@pytest.mark.realtime
def test_record_on_the_emulated_chain_posed_by_hand(tmp_path: Path) -> None:
    robot = mk.load_robot(PAN_TILT)
    trace, out = tmp_path / "trace.jsonl", tmp_path / "look.toml"
    poses = [[0.0, 0.0], [40.0, 20.0], [-30.0, -10.0], [10.0, 30.0]]
    with Emulator(PAN_TILT, trace=trace) as emu:
        rec = Recorder("--robot", str(PAN_TILT), "--port", emu.port, "-o", str(out), "--torque-at-end", "on")
        rec.expect("goes off now")
        rec.send("")  # yes, go on
        rec.expect("Enter: capture")
        assert emu.move_by_hand({1: 80.0, 2: 5.0}) == []
        rec.send("")
        rec.expect("keyframe 1 at 0.00 s: pan 80.0, tilt 5.0")
        rec.send("u")  # not that one
        rec.expect("undone: keyframe 1")
        assert emu.move_by_hand({2: 70.0}) == []
        rec.send("")
        rec.expect("not captured: joint tilt is at 70.0 deg, outside its limits -45..45")
        for k, pose in enumerate(poses):
            assert emu.move_by_hand({1: pose[0], 2: pose[1]}) == []
            rec.send("")
            rec.expect(f"keyframe {k + 1} at {k:.2f} s")
        rec.send("q")
        code, said, err = rec.finish()
        assert code == 0, err
        assert "torque on, holding" in said
        assert f"wrote {out}: 4 keyframes, within every limit" in said
        # torque is back on: the servos now resist a hand
        assert len(emu.move_by_hand({1: 0.0})) == 1
    motion = mk.load_motion(out)
    assert motion.method == "quintic" and not motion.loop
    curve = motion.curve()
    got = np.degrees(curve([0.0, 1.0, 2.0, 3.0]))
    np.testing.assert_allclose(got, [ticks_of(robot, p) for p in poses], atol=1e-9)
    check = subprocess.run([sys.executable, "-m", "motionkit", "check", str(out)], capture_output=True, check=False)
    assert check.returncode == 0
    # on the wire: torque off for both before any capture; at the end, goals at the present
    # position first, then torque on (so no servo can jump to a stale goal)
    writes = [json.loads(line) for line in trace.read_text(encoding="utf-8").splitlines()]
    writes = [w for w in writes if w["instruction"] == "sync_write"]
    order = [(w["address"], w["values"]) for w in writes]
    assert order[0] == (X["Torque Enable"], {"1": 0, "2": 0})
    goal, torque_on = order[-2], order[-1]
    assert goal[0] == X["Goal Position"] and torque_on == (X["Torque Enable"], {"1": 1, "2": 1})
    assert [goal[1]["1"], goal[1]["2"]] == [
        int(j.to_ticks(math.radians(p))) for j, p in zip(robot.joints, poses[-1], strict=True)
    ]


@pytest.mark.realtime
def test_record_too_fast_for_the_limits_keeps_the_file_and_says_why(tmp_path: Path) -> None:
    out = tmp_path / "fast.toml"
    with Emulator(PAN_TILT) as emu:
        rec = Recorder("--robot", str(PAN_TILT), "--port", emu.port, "-o", str(out), "--spacing", "0.05", "--yes")
        rec.expect("Enter: capture")
        for k, pose in enumerate([[0.0, 0.0], [80.0, 40.0], [-80.0, -40.0]]):
            emu.move_by_hand({1: pose[0], 2: pose[1]})
            rec.send("")
            rec.expect(f"keyframe {k + 1}")
        rec.send("q")
        code, said, err = rec.finish()
    assert code == 1
    assert "breaks a limit: pan: velocity" in err
    assert f"motionkit retime {out}" in err
    assert "torque as it was" in said
    assert mk.load_motion(out).times_s.tolist() == [0.0, 0.05, 0.1]  # written all the same: nothing lost


@pytest.mark.realtime
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["-o", "x.txt"], "a motion file ends in .toml"),
        (["--method", "wobbly"], "is not a method"),
        (["--torque-at-end", "maybe"], "takes restore, on or off"),
        (["--loop", "--spacing", "0"], "--loop needs a --spacing"),
        ([], "cannot open /dev/nonexistent-port"),
    ],
)
def test_record_refuses_bad_arguments_with_exit_2(tmp_path: Path, args: list[str], message: str) -> None:
    command = [sys.executable, "-m", "motionkit", "record", "--robot", str(PAN_TILT)]
    command += ["--port", "/dev/nonexistent-port", "-o", str(tmp_path / "m.toml"), *args]  # the last -o counts
    done = subprocess.run(command, capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 2, done.stderr
    assert message in done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "m.toml").exists()


@pytest.mark.realtime
def test_a_chain_lost_mid_session_keeps_the_keyframes_captured(tmp_path: Path) -> None:
    out = tmp_path / "kept.toml"
    with Emulator(PAN_TILT) as emu:
        rec = Recorder("--robot", str(PAN_TILT), "--port", emu.port, "-o", str(out), "--yes")
        rec.expect("Enter: capture")
        for k, pose in enumerate([[0.0, 0.0], [20.0, 10.0]]):
            emu.move_by_hand({1: pose[0], 2: pose[1]})
            rec.send("")
            rec.expect(f"keyframe {k + 1}")
        emu.stop()  # the cable pulled
        rec.send("")
        code, _, err = rec.finish()
    assert code == 1
    assert "keeping the 2 keyframes captured" in err
    assert "Traceback" not in err
    assert mk.load_motion(out).times_s.tolist() == [0.0, 1.0]


@pytest.mark.realtime
def test_the_end_of_the_input_at_the_prompt_changes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "none.toml"
    with Emulator(PAN_TILT, trace=tmp_path / "trace.jsonl") as emu:
        rec = Recorder("--robot", str(PAN_TILT), "--port", emu.port, "-o", str(out))
        rec.expect("goes off now")
        code, said, _ = rec.finish()  # the input ends (communicate closes it)
    assert code == 0 and "nothing changed" in said
    records = [json.loads(line) for line in (tmp_path / "trace.jsonl").read_text(encoding="utf-8").splitlines()]
    assert not [r for r in records if r["instruction"] == "sync_write"]  # no torque change was sent
    assert not out.exists()


def test_a_recording_saves_as_a_motion_that_loads_and_checks_without_servos(tmp_path: Path) -> None:
    """The teach session's file, as a library call: written beside its robot by a relative
    path, checked exactly; a loop closes one spacing after the last keyframe."""
    robot = mk.load_robot(PAN_TILT)
    recording = Recording(robot, 1.0)
    with pytest.raises(mk.InputError, match="a motion needs 2 keyframes or more, 0 captured"):
        recording.save(tmp_path / "none.toml")
    for pose in ([0.0, 0.0], [20.0, 10.0], [-20.0, 5.0]):
        assert recording.capture(np.radians(pose), 0.0) is None
    doc = recording.save(tmp_path / "nod.toml", "natural", loop=True)
    assert doc["ok"] and doc["loop"] and doc["duration_s"] == pytest.approx(3.0)
    loaded = mk.load_motion(tmp_path / "nod.toml")
    assert loaded.robot.path.resolve() == PAN_TILT.resolve()
    assert np.allclose(np.degrees(loaded.curve()(1.0)[0]), [20.0, 10.0])
