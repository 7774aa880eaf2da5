"""The RoboPlus importer on the real files in shared/data/mtn, and on small made-up ones."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import numpy as np
import pytest

from motionkit.errors import ProfileError
from motionkit.profiles import Motion, SequenceMotion, load_motion, load_robot
from motionkit.profiles.mtn import import_mtn, keyframes, parse_mtn
from tests.paths import ROOT

DATA = ROOT.parent / "shared" / "data" / "mtn"
PREMIUM = DATA / "bio_prm_humanoidtypea_en.mtn"
GP = DATA / "bio_gp_humanoid_kr.mtn"
ROBOT = ROOT / "profiles" / "bioloid" / "robot.toml"
# CI always has shared/ beside the clone, so there a missing file fails rather than skips
needs_data = pytest.mark.skipif(
    not PREMIUM.exists() and not os.environ.get("CI"), reason="shared/data is not beside this checkout"
)


@needs_data
@pytest.mark.parametrize("path", [PREMIUM, GP], ids=["premium 1.00", "gp 1.01 with BOM"])
def test_all_255_pages_of_both_files_are_read(path: Path) -> None:
    mtn = parse_mtn(path)
    assert len(mtn.pages) == 255
    assert [p.number for p in mtn.pages] == list(range(1, 256))
    assert mtn.enabled == tuple(range(1, 19))
    assert all(len(s.ticks) == 26 for p in mtn.pages for s in p.steps)
    assert all(len(p.steps) <= 7 for p in mtn.pages)
    assert mtn.version == ("1.00" if path == PREMIUM else "1.01")


@needs_data
def test_a_known_page_equals_the_files_numbers() -> None:
    bow = parse_mtn(PREMIUM).pages[0]
    assert bow.name == "Bow" and (bow.next_page, bow.exit_page, bow.repeat, bow.speed_rate) == (0, 0, 1, 1.0)
    assert bow.steps[0].ticks[:7] == (512, 335, 688, 279, 744, 462, 561)
    assert (bow.steps[2].pause_s, bow.steps[2].play_s) == (0.496, 1.0)
    robot = load_robot(ROBOT)
    times, poses, _ = keyframes(bow, robot, tuple(range(1, 19)))
    # PLAY is the time to reach a step; PAUSE holds it (a second keyframe at the same pose)
    assert times == pytest.approx([0.0, 0.496, 1.496, 1.992, 2.992, 3.288, 3.688])
    assert poses[2] == poses[3]
    # ticks -> degrees through the robot's directions: id 1 (right, +1) and id 2 (left, -1)
    assert poses[0][0] == (335 - 512) * 300 / 1024
    assert poses[0][1] == -(688 - 512) * 300 / 1024


@needs_data
def test_speed_rate_divides_play_times() -> None:
    bravo = parse_mtn(PREMIUM).pages[1]
    assert bravo.speed_rate == 1.5
    times, _, _ = keyframes(bravo, load_robot(ROBOT), tuple(range(1, 19)))
    assert times[1] == pytest.approx(0.496 / 1.5)


@needs_data
def test_import_writes_loadable_motions_whose_ticks_round_trip_exactly(tmp_path: Path) -> None:
    robot = load_robot(ROBOT)
    mtn = parse_mtn(PREMIUM)
    report = import_mtn(mtn, robot, tmp_path)
    assert len(report.motions) == sum(1 for p in mtn.pages if p.steps) == 225
    assert not report.skipped  # every page, and every chain of pages, loads
    for path in report.sequences:  # every sequence written loads
        assert isinstance(load_motion(path), SequenceMotion)
    for path in report.motions:
        motion = load_motion(path)
        assert isinstance(motion, Motion) and motion.method == "monotone"
        page = mtn.pages[int(path.name[:3]) - 1]
        first_keyframe = tomllib.loads(path.read_text(encoding="utf-8"))["keyframe"][0]
        for degrees, name in zip(first_keyframe["pose_deg"], motion.joints, strict=True):
            joint = robot.joint(name)
            # the file's degrees -> ticks -> degrees is exact, and the ticks are the page's
            tick = int(joint.ticks_from_degrees(degrees))
            assert tick == page.steps[0].ticks[joint.id]
            assert float(joint.degrees_from_ticks(tick)) == degrees
            assert int(joint.to_ticks(np.radians(degrees))) == tick
        first = page.steps[0].ticks
        assert [int(robot.joint(n).to_ticks(motion.poses_rad[0, j])) for j, n in enumerate(motion.joints)] == [
            first[robot.joint(n).id] for n in motion.joints
        ]
    sequences = {p.name: p for p in report.sequences}
    bravo = load_motion(sequences["002-bravo.sequence.toml"])
    assert isinstance(bravo, SequenceMotion)
    assert [p.motion.path.name for p in bravo.parts][:2] == ["002-bravo.toml", "003.toml"]
    assert bravo.parts[1].transition_s == pytest.approx(parse_mtn(PREMIUM).pages[2].steps[0].play_s / 1.5)


def test_a_bom_and_a_korean_page_name_import(tmp_path: Path) -> None:
    pose = " ".join(["512"] * 26)
    moved = " ".join(["512", "600", *(["512"] * 24)])
    text = (
        "\ufefftype=motion\nversion=1.01\nenable=0 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 0 0 0 0 0 0 0\n"
        "motor_type=0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "page_begin\nname=인사\ncompliance=5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5\n"
        f"play_param=0 0 2 1.0 32\nstep={pose} 0.000 0.500\nstep={moved} 0.200 0.800\npage_end\n"
        "page_begin\nname=\ncompliance=5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5 5\nplay_param=0 0 1 1.0 32\npage_end\n"
    )
    source = tmp_path / "greeting.mtn"
    source.write_text(text, encoding="utf-8")
    report = import_mtn(parse_mtn(source), load_robot(ROBOT), tmp_path / "out")
    assert [p.name for p in report.motions] == ["001.toml"]
    motion = load_motion(report.motions[0])
    assert motion.name == "인사"
    assert isinstance(motion, Motion) and motion.times_s.tolist() == [0.0, 0.8, 1.0]
    sequence = load_motion(report.sequences[0])  # REPEAT 2 becomes a sequence of two plays
    assert isinstance(sequence, SequenceMotion) and sequence.parts[0].loops == 2


def test_a_page_beyond_a_joints_limits_is_skipped_naming_its_step_and_joint(tmp_path: Path) -> None:
    pose = " ".join(["512"] * 26)
    good = (
        "page_begin\nname=fine\ncompliance="
        + " ".join(["5"] * 26)
        + f"\nplay_param=0 0 1 1.0 32\nstep={pose} 0.0 0.5\n"
    )
    bad = " ".join(["512"] * 5 + ["0"] + ["512"] * 20)  # id 5 (r_elbow) at tick 0: -150 deg
    text = (
        "type=motion\nversion=1.00\nenable=0" + " 1" * 18 + " 0" * 7 + "\nmotor_type=" + " ".join(["0"] * 26) + "\n"
        f"{good}step={pose} 0.0 1.0\npage_end\n"
        "page_begin\nname=reach\ncompliance=" + " ".join(["5"] * 26) + "\nplay_param=0 0 1 1.0 32\n"
        f"step={pose} 0.0 0.5\nstep={bad} 0.0 0.5\npage_end\n"
    )
    source = tmp_path / "reach.mtn"
    source.write_text(text, encoding="utf-8")
    robot = tmp_path / "robot.toml"  # the Premium with its right arm (ids 1, 3, 5) kept to +-100 deg
    robot.write_text(
        ROBOT.read_text(encoding="utf-8").replace(
            "min_deg = -150.0\nmax_deg = 149.70703125", "min_deg = -100.0\nmax_deg = 100.0", 3
        ),
        encoding="utf-8",
    )
    report = import_mtn(parse_mtn(source), load_robot(robot), tmp_path / "out")
    assert [p.name for p in report.motions] == ["001-fine.toml"]
    assert report.skipped == (
        "page 2 (reach): step 2, joint r_elbow: pose -150 deg is outside the joint's limits -100..100 deg",
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("type=motion\nversion=2.00\n", "not a RoboPlus Motion file"),
        ("type=motion\nversion=1.00\nenable=0 1\n", "line 3: enable has 2 values, expected 26"),
        (
            "type=motion\nversion=1.00\nenable=" + " ".join(["1"] * 26) + "\npage_begin\nstep=1 2 3\npage_end\n",
            "line 5: step has 3 values, expected 28",
        ),
        (
            "type=motion\nversion=1.00\nenable=" + " ".join(["1"] * 26) + "\npage_begin\nname=x\n",
            "the last page has no page_end",
        ),
        ("type=motion\nversion=1.00\nbogus\npage_end\n", "line 4: page_end outside a page"),
    ],
)
def test_malformed_mtn_files_name_the_line(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.mtn"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ProfileError, match=message):
        parse_mtn(path)
