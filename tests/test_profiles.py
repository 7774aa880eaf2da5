"""Robot and motion files: the malformed corpus, fuzzed documents, the shipped profiles."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import motionkit as mk
from motionkit.errors import ProfileError
from motionkit.profiles import Motion, SequenceMotion, load_motion, load_robot
from motionkit.profiles.writer import value
from tests.paths import ROOT

MALFORMED = Path(__file__).parent / "data" / "malformed"
CORPUS = sorted(p for p in MALFORMED.glob("*.toml") if p.name.startswith(("motion-", "robot-")))
SHIPPED = sorted(p for p in (ROOT / "profiles").glob("*/*.toml") if p.name != "robot.toml")


def expectations(path: Path) -> dict[str, str]:
    found = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        match = re.match(r"# (expect|keyframe|joint|file): (.*)", line)
        if match:
            found[match.group(1)] = match.group(2)
    return found


def copy_robot(folder: Path) -> None:
    """The corpus's good two-joint robot, beside a motion written in ``folder``."""
    (folder / "robot.toml").write_text((MALFORMED / "robot.toml").read_text(encoding="utf-8"), encoding="utf-8")


def test_the_corpus_covers_every_error_class() -> None:
    assert len(CORPUS) >= 40


@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.stem)
def test_each_malformed_file_gets_one_line_naming_the_file_keyframe_and_joint(path: Path) -> None:
    expected = expectations(path)
    loader = load_robot if path.name.startswith("robot-") else load_motion
    with pytest.raises(ProfileError) as caught:
        loader(path)
    err = caught.value
    message = str(err)
    assert "\n" not in message
    assert re.search(expected["expect"], message), message
    # the file at fault: this one, or the one it refers to where the fault is there
    assert Path(err.file).name == expected.get("file", path.name), message
    assert message.startswith(str(err.file))
    if "keyframe" in expected:
        assert err.keyframe == int(expected["keyframe"]), message
        assert f"keyframe {expected['keyframe']}" in message
    if "joint" in expected:
        assert err.joint == expected["joint"], message
        assert f"joint {expected['joint']}" in message


# ------------------------------------------------------------------- fuzzed documents
KEYS = ["name", "robot", "method", "loop", "period_s", "joints", "tension", "t_s", "pose_deg", "bias", "x"]
scalars = st.one_of(
    st.booleans(),
    st.integers(-5, 5),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["robot.toml", "natural", "coxa", "femur", "quintic", "", "é"]),
)
values = st.recursive(
    scalars,
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.sampled_from(["coxa", "femur", "q"]), inner, max_size=3)
    ),
    max_leaves=6,
)
tables = st.dictionaries(st.sampled_from(KEYS), values, max_size=6)


def render(motion: dict[str, object], keyframes: list[dict[str, object]]) -> str:
    lines = ["[motion]", *(f"{k} = {value(v)}" for k, v in motion.items())]
    for table in keyframes:
        lines += ["[[keyframe]]", *(f"{k} = {value(v)}" for k, v in table.items())]
    return "\n".join(lines) + "\n"


@given(motion=tables, keyframes=st.lists(tables, max_size=4))
def test_fuzzed_documents_load_or_fail_with_a_profile_error(
    tmp_path_factory: pytest.TempPathFactory, motion: dict[str, object], keyframes: list[dict[str, object]]
) -> None:
    folder = tmp_path_factory.mktemp("fuzz")
    copy_robot(folder)
    path = folder / "motion.toml"
    path.write_text(render(motion, keyframes), encoding="utf-8")
    try:
        loaded = load_motion(path)
    except ProfileError as err:
        assert str(err).startswith(str(path)) or "robot" in str(err)
        return
    assert isinstance(loaded, Motion) and loaded.curve().joints == len(loaded.joints)


@given(data=st.binary(max_size=200))
def test_random_bytes_fail_with_a_profile_error(tmp_path_factory: pytest.TempPathFactory, data: bytes) -> None:
    path = tmp_path_factory.mktemp("bytes") / "motion.toml"
    path.write_bytes(data)
    with pytest.raises(ProfileError):
        load_motion(path)


# ----------------------------------------------------------------------- the loaders
def test_load_robot_reads_joints_in_radians() -> None:
    robot = load_robot(ROOT / "profiles/hexapod/robot.toml")
    assert robot.protocol == 2 and robot.baud == 1_000_000 and len(robot.joints) == 18
    femur = robot.joint("femur_rf")
    assert femur.id == 11 and femur.direction == -1 and femur.model.name == "XL430-W250"
    assert femur.max_rad == pytest.approx(np.radians(90.0))
    limits = robot.limits()
    assert limits.names == robot.names and limits.max_jerk_rad_s3 is not None


def test_load_motion_gives_its_robot_curve_and_limits() -> None:
    motion = load_motion(ROOT / "profiles/hexapod/tripod.toml")
    assert isinstance(motion, Motion)
    assert motion.loop and motion.period_s == pytest.approx(1.2)
    assert motion.curve().periodic and motion.curve().duration_s == pytest.approx(1.2)
    assert motion.limits.joints == 18
    assert np.allclose(motion.curve()(motion.times_s), motion.poses_rad, atol=1e-12)


def test_poses_as_tables_by_joint_name_and_per_keyframe_options(tmp_path: Path) -> None:
    copy_robot(tmp_path)
    path = tmp_path / "tcb.toml"
    path.write_text(
        """[motion]
name = "tcb"
robot = "robot.toml"
method = "kochanek-bartels"
tension = 0.2
[[keyframe]]
t_s = 0.0
pose_deg = { femur = 10.0, coxa = 0.0 }
[[keyframe]]
t_s = 0.5
pose_deg = [10.0, 20.0]
continuity = 0.5
[[keyframe]]
t_s = 1.0
pose_deg = [0.0, 10.0]
""",
        encoding="utf-8",
    )
    motion = load_motion(path)
    assert isinstance(motion, Motion)
    assert np.allclose(np.degrees(motion.poses_rad[0]), [0.0, 10.0])
    assert motion.options["tension"].ravel().tolist() == [0.2, 0.2, 0.2]
    assert motion.options["continuity"].ravel().tolist() == [0.0, 0.5, 0.0]
    assert mk.continuity_report(motion.curve()).label(0) == "C0"  # continuity 0.5 at keyframe 1


def test_bezier_handles_and_quintic_rest_from_files(tmp_path: Path) -> None:
    copy_robot(tmp_path)
    path = tmp_path / "bezier.toml"
    path.write_text(
        """[motion]
name = "b"
robot = "robot.toml"
method = "bezier"
[[keyframe]]
t_s = 0.0
pose_deg = [0.0, 0.0]
handle_out_deg = [5.0, 5.0]
[[keyframe]]
t_s = 1.0
pose_deg = [10.0, 10.0]
handle_in_deg = [5.0, 10.0]
""",
        encoding="utf-8",
    )
    motion = load_motion(path)
    assert isinstance(motion, Motion)
    assert np.allclose(np.degrees(motion.options["handles_rad"]), [[[5.0, 5.0], [5.0, 10.0]]])
    arm = load_motion(ROOT / "profiles/arm/pick-and-place.toml")
    assert isinstance(arm, Motion) and arm.method == "quintic"
    assert np.allclose(arm.curve()(arm.times_s, 1), 0.0, atol=1e-12)  # at rest on every keyframe


def test_a_sequence_joins_its_parts_at_c2() -> None:
    walk = load_motion(ROOT / "profiles/hexapod/walk.toml")
    assert isinstance(walk, SequenceMotion)
    assert [(p.motion.name, p.loops) for p in walk.parts] == [("stand-up", 1), ("tripod", 4), ("sit-down", 1)]
    curve = walk.curve()
    assert mk.continuity_report(curve).overall == 2
    stand, sit = walk.parts[0].motion, walk.parts[2].motion
    assert np.allclose(curve([curve.start_s]), stand.curve()([stand.curve().start_s]))
    assert np.allclose(curve([curve.end_s]), sit.curve()([sit.curve().end_s]))
    assert curve.duration_s > 4 * 1.2 + 2.5 + 2.5  # the parts, plus two transitions
    assert mk.check_limits(curve, walk.limits).ok


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_shipped_profile_passes_check(path: Path) -> None:
    motion = load_motion(path)
    report = mk.check_limits(motion.curve(), motion.limits)
    assert report.ok, [str(v) for v in report.violations]


def test_every_servo_model_round_trips_ticks() -> None:
    from motionkit.servo_models import catalogue

    for model in catalogue().values():
        ticks = np.arange(model.min_tick, model.max_tick + 1)
        angles = (ticks - model.zero_tick) * model.rad_per_tick
        back = np.rint(model.zero_tick + angles / model.rad_per_tick).astype(int)
        assert np.array_equal(back, ticks), model.name
