"""Cartesian keyframes in motion files: a link's place (and orientation, or an axis pointing)
resolved into joint angles by inverse kinematics when the file loads, through the real loader
and CLI: the shipped arm's pick-and-place told in places, the pan-tilt looking at points, the
Bioloid GP (a public URDF) lifting a foot with the other planted, and mirrored."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.kinematics import link_frames, load_urdf, rpy_matrix
from tests.clirun import invoke
from tests.paths import ROOT

ARM = ROOT / "profiles" / "arm"
PAN_TILT = ROOT / "profiles" / "pan-tilt"
GP = ROOT / "profiles" / "bioloid-gp"


def test_the_shipped_pick_and_place_in_places_puts_the_hand_where_each_keyframe_says() -> None:
    import tomllib

    path = ARM / "pick-and-place-xyz.toml"
    motion = mk.load_motion(path)
    description = load_urdf(motion.robot.urdf)
    tables = tomllib.loads(path.read_text(encoding="utf-8"))["keyframe"]
    placed = 0
    for pose, table in zip(motion.poses_rad, tables, strict=True):
        frame = link_frames(description, dict(zip(motion.joints, pose, strict=True)))["hand"][0]
        if "link" in table:
            assert np.linalg.norm(frame[:3, 3] - table["xyz_m"]) <= 1e-5
            goal = rpy_matrix(*np.radians(table["rpy_deg"]))
            assert math.acos(min(1.0, (np.trace(frame[:3, :3].T @ goal) - 1) / 2)) <= 1e-4
            assert math.isclose(math.degrees(pose[-1]), table["pose_deg"]["gripper"])  # held as given
            placed += 1
        for j, name in enumerate(motion.joints):
            joint = motion.robot.joint(name)
            assert joint.min_rad <= pose[j] <= joint.max_rad
    assert placed == 8
    checked = invoke(["check", str(path)])
    assert checked.exit_code == 0, checked.output
    simulated = invoke(["simulate", str(path)])
    assert simulated.exit_code == 0, simulated.output


def test_retime_keeps_the_cartesian_keys(tmp_path: Path) -> None:
    out = tmp_path / "fast.toml"
    result = invoke(["retime", str(ARM / "pick-and-place-xyz.toml"), "-o", str(out)])
    assert result.exit_code == 0, result.output
    text = out.read_text(encoding="utf-8")
    assert text.count('link = "hand"') == 8 and "xyz_m = [0.22, 0.18, 0.1]" in text
    before, after = mk.load_motion(ARM / "pick-and-place-xyz.toml"), mk.load_motion(out)
    assert np.allclose(before.poses_rad, after.poses_rad)  # resolved again, the same joints
    assert after.duration_s < before.duration_s


def head_file(folder: Path, keys: list[str]) -> Path:
    lines = ["[motion]", 'name = "look"', f'robot = "{PAN_TILT / "robot.toml"}"', 'method = "natural"', ""]
    for k, key in enumerate(keys):
        lines += ["[[keyframe]]", f"t_s = {k * 1.0}", key, ""]
    path = folder / "look.toml"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def test_the_head_looks_at_each_point_a_keyframe_names(tmp_path: Path) -> None:
    points = [[1.0, 0.0, 0.1], [0.8, 0.5, 0.3], [0.8, -0.4, -0.1]]
    keys = ['link = "camera"\naxis = [1.0, 0.0, 0.0]\nlook_at_m = ' + str(p) for p in points]
    motion = mk.load_motion(head_file(tmp_path, keys))
    description = load_urdf(motion.robot.urdf)
    for pose, point in zip(motion.poses_rad, points, strict=True):
        frame = link_frames(description, dict(zip(motion.joints, pose, strict=True)))["camera"][0]
        toward = (np.array(point) - frame[:3, 3]) / np.linalg.norm(np.array(point) - frame[:3, 3])
        assert math.degrees(math.acos(min(1.0, float(frame[:3, 0] @ toward)))) < 0.01


@pytest.mark.parametrize(
    ("key", "message"),
    [
        (
            'link = "camera"\naxis = [1.0, 0.0, 0.0]\nlook_at_m = [-1.0, 0.0, 0.2]',
            r"keyframe 1: link 'camera': pointing as asked is out of reach",
        ),
        (
            'link = "camera"\nxyz_m = [0.0, 0.0, 2.0]',
            r"keyframe 1: link 'camera': \(0\.0, 0\.0, 2000\.0\) mm is out of reach",
        ),
        ('link = "camra"\nxyz_m = [0.1, 0.0, 0.1]', "the URDF has no link 'camra'"),
        ('link = "camera"\nxyz_m = [0.1, 0.0]', "xyz_m must be an array of 3 numbers"),
        (
            "xyz_m = [0.1, 0.0, 0.1]\npose_deg = [0.0, 0.0]",
            "xyz_m is a key of a Cartesian keyframe, which names its link",
        ),
        (
            'link = "camera"\nxyz_m = [0.1, 0.0, 0.1]\npose_deg = [0.0, 0.0]',
            "pose_deg on a Cartesian keyframe is a table",
        ),
        ('link = "camera"\nxyz_m = [0.1, 0.0, 0.1]\npose_deg = { pan = 0.0, tilt = 0.0 }', "none to solve for"),
    ],
)
def test_a_keyframe_that_cannot_be_resolved_is_one_line_naming_it(tmp_path: Path, key: str, message: str) -> None:
    path = head_file(tmp_path, ["pose_deg = [0.0, 0.0]", key])
    with pytest.raises(mk.ProfileError, match=message):
        mk.load_motion(path)
    result = invoke(["check", str(path)])
    assert result.exit_code == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_a_foot_lifted_with_the_other_planted_and_mirrored(tmp_path: Path) -> None:
    """The Bioloid GP (its URDF is public) lifts its left foot 2 cm, level: its left leg solved,
    its right leg held where it stands by pose_deg, so the right foot stays planted. Mirrored,
    the right foot lifts and the left stays."""
    robot = mk.load_robot(GP / "robot.toml")
    description = load_urdf(robot.urdf)
    legs = [n for n in robot.names if n[2:] in ("hip", "thigh", "shin", "heel", "foot")]
    stand = {"l_thigh": 0.3, "r_thigh": -0.3, "l_shin": -0.6, "r_shin": 0.6, "l_heel": 0.3, "r_heel": -0.3}
    frames = link_frames(description, stand)
    lifted = frames["l_foot"][0, :3, 3] + [0.0, 0.0, 0.02]
    level = frames["l_foot"][0, :3, :3]
    rpy = [
        math.degrees(math.atan2(level[2, 1], level[2, 2])),
        math.degrees(-math.asin(level[2, 0])),
        math.degrees(math.atan2(level[1, 0], level[0, 0])),
    ]
    start = ", ".join(f"{n} = {math.degrees(stand.get(n, 0.0))!r}" for n in legs)
    held = ", ".join(f"{n} = {math.degrees(stand.get(n, 0.0))!r}" for n in legs if n.startswith("r_"))
    names = ", ".join(f'"{n}"' for n in legs)
    lines = ["[motion]", 'name = "lift"', f'robot = "{GP / "robot.toml"}"', f"joints = [{names}]", ""]
    lines += ["[[keyframe]]", "t_s = 0.0", f"pose_deg = {{ {start} }}", ""]
    lines += ["[[keyframe]]", "t_s = 1.5", 'link = "l_foot"', f"xyz_m = {lifted.tolist()}", f"rpy_deg = {rpy}"]
    lines += [f"pose_deg = {{ {held} }}", ""]
    path = tmp_path / "lift.toml"
    path.write_text("\n".join(lines), encoding="utf-8")
    motion = mk.load_motion(path)
    after = link_frames(description, dict(zip(motion.joints, motion.poses_rad[1], strict=True)))
    assert np.allclose(after["l_foot"][0, :3, 3], lifted, atol=1e-5)
    assert np.allclose(after["l_foot"][0, :3, :3], level, atol=1e-4)  # level
    assert np.allclose(after["r_foot"][0], frames["r_foot"][0], atol=1e-12)  # planted
    checked = invoke(["check", str(path)])
    assert checked.exit_code == 0 and "OK: every joint stays within" in checked.output, checked.output
    mirrored = tmp_path / "lift-mirrored.toml"
    result = invoke(["mirror", str(path), "-o", str(mirrored)])
    assert result.exit_code == 0, result.output
    assert "Cartesian keyframe(s) are written as the joint angles" in mirrored.read_text(encoding="utf-8")
    m = mk.load_motion(mirrored)
    first, then = (link_frames(description, dict(zip(m.joints, pose, strict=True))) for pose in m.poses_rad)
    assert np.allclose(then["r_foot"][0, :3, 3], first["r_foot"][0, :3, 3] + [0.0, 0.0, 0.02], atol=1e-5)
    assert np.allclose(then["l_foot"][0], first["l_foot"][0], atol=1e-12)
