"""Composition in files and at the command line: mirror pairs in robot.toml, `motionkit mirror`,
mirrored sequence parts and layered motion files, through the real loaders."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import motionkit as mk
from motionkit import compose as cp
from tests.clirun import invoke
from tests.paths import HEXAPOD, copy_files

HEX = HEXAPOD.parent  # the shipped hexapod's folder
TRIPOD = HEX / "tripod.toml"
WALK = ("robot.toml", "ripple.toml", "tripod.toml", "hexapod.urdf")

ARM_ROBOT = """[robot]
name = "two-arms"

[bus]
protocol = 2
baud = 1000000
{joints}
"""
JOINT = """
[[joint]]
name = "{name}"
id = {id}
model = "XL430-W250"
min_deg = -120.0
max_deg = 120.0
max_velocity_deg_s = 400.0
max_acceleration_deg_s2 = 8000.0
{extra}"""


def two_arms(folder: Path, extras: dict[str, str] | None = None) -> Path:
    """A robot of two arms and a waist: l_shoulder/r_shoulder flip, l_elbow/r_elbow do not, the
    waist (a centre joint) flips."""
    extras = extras or {
        "l_shoulder": 'mirror = "r_shoulder"\nmirror_flips = true',
        "l_elbow": 'mirror = "r_elbow"',
        "waist": 'mirror = "waist"\nmirror_flips = true',
    }
    names = ["l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "waist"]
    joints = "".join(JOINT.format(name=n, id=k + 1, extra=extras.get(n, "")) for k, n in enumerate(names))
    path = folder / "robot.toml"
    path.write_text(ARM_ROBOT.format(joints=joints), encoding="utf-8")
    return path


def keyframe_file(folder: Path, method: str, options: str = "", keyframe_options: list[str] | None = None) -> Path:
    poses = [[10, -20, 30, 5, 0], [40, 10, -30, 25, 15], [-20, 35, 60, -10, -25], [5, -5, 10, 20, 8]]
    lines = [
        "[motion]",
        f'name = "{method}"',
        'robot = "robot.toml"',
        f'method = "{method}"',
        'joints = ["l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "waist"]',
        options,
    ]
    for k, pose in enumerate(poses):
        lines += ["", "[[keyframe]]", f"t_s = {k * 0.8}", f"pose_deg = {pose}"]
        if keyframe_options:
            lines.append(keyframe_options[k])
    path = folder / f"{method}.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


FAMILIES = [
    ("natural", "", None),
    ("catmull-rom", "tension = 0.2", None),
    ("kochanek-bartels", "", ["bias = 0.3", "bias = -0.2", "tension = 0.1", "continuity = 0.0"]),
    ("bezier", "clamp_overshoot = true", None),
    (
        "clamped",
        "end_velocities_deg_s = [{ l_shoulder = 10.0, r_elbow = -5.0, r_shoulder = 0.0, l_elbow = 0.0, waist = 3.0 }, 0.0]",
        None,
    ),
    (
        "hermite",
        "",
        ["velocity_deg_s = 0.0", "velocity_deg_s = [10, -5, 0, 20, 4]", "velocity_deg_s = 3.0", "velocity_deg_s = 0.0"],
    ),
    ("quintic", "", None),
    ("monotone", "", None),
    ("lagrange", "", None),
    ("b-spline", "", None),
    ("linear", "", None),
]


@pytest.mark.parametrize(("method", "options", "per_key"), FAMILIES, ids=[f[0] for f in FAMILIES])
def test_a_mirrored_file_is_the_mirrored_curve_exactly_for_every_family(
    tmp_path: Path, method: str, options: str, per_key: list[str] | None
) -> None:
    robot = mk.load_robot(two_arms(tmp_path))
    source = keyframe_file(tmp_path, method, options, per_key)
    out = tmp_path / "out" / "mirrored.toml"
    out.parent.mkdir()
    result = invoke(["mirror", str(source), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert f"wrote {out}: {method}-mirrored, 5 joints mirrored" in result.stderr
    mirrored = mk.load_motion(out)
    expected = cp.mirror(mk.load_motion(source), robot.mirroring()).curve
    t = np.linspace(0.0, expected.end_s, 3001)
    assert np.abs(mirrored.curve()(t) - expected(t)).max() < 1e-12
    twice = invoke(["mirror", str(out), "-o", str(tmp_path / "twice.toml")])
    assert twice.exit_code == 0, twice.output
    back = mk.load_motion(tmp_path / "twice.toml").curve()
    assert np.abs(back(t) - mk.load_motion(source).curve()(t)).max() < 1e-12  # twice: the motion itself


def test_the_mirrored_tripod_is_the_tripod_half_a_stride_on(tmp_path: Path) -> None:
    """The shipped hexapod declares its pairs: left for right, the tripod's two tripods swap,
    which is the same gait half a stride (0.6 s) later."""
    out = tmp_path / "tripod-mirrored.toml"
    result = invoke(["mirror", str(TRIPOD), "-o", str(out)])
    assert result.exit_code == 0, result.output
    tripod, mirrored = mk.load_motion(TRIPOD).curve(), mk.load_motion(out).curve()
    t = np.linspace(0.0, 2.4, 2001)
    assert np.abs(mirrored(t) - tripod(t + 0.6)).max() < 1e-12
    assert invoke(["check", str(out)]).exit_code == 0


@pytest.mark.parametrize(
    ("extras", "message"),
    [
        (
            {"l_shoulder": 'mirror = "r_shoulderr"'},
            "mirror 'r_shoulderr' is not a joint of the file (did you mean 'r_shoulder'?)",
        ),
        ({"l_shoulder": 'mirror = "r_shoulder"', "r_shoulder": 'mirror = "l_elbow"'}, "whose own mirror is 'l_elbow'"),
        ({"l_shoulder": 'mirror = "r_shoulder"', "l_elbow": 'mirror = "r_shoulder"'}, "is the counterpart of"),
        (
            {
                "l_shoulder": 'mirror = "r_shoulder"\nmirror_flips = true',
                "r_shoulder": 'mirror = "l_shoulder"\nmirror_flips = false',
            },
            "a pair has one sign rule",
        ),
        ({"waist": "mirror_flips = true"}, "mirror_flips needs mirror = the counterpart's name"),
    ],
)
def test_bad_mirror_pairs_are_one_line_naming_the_joint(tmp_path: Path, extras: dict[str, str], message: str) -> None:
    with pytest.raises(mk.ProfileError, match=message.replace("(", r"\(").replace(")", r"\)").replace("?", r"\?")):
        mk.load_robot(two_arms(tmp_path, extras))


def test_mirror_refuses_a_motion_whose_joints_have_no_counterpart(tmp_path: Path) -> None:
    two_arms(tmp_path, {"l_shoulder": 'mirror = "r_shoulder"'})
    source = keyframe_file(tmp_path, "natural")
    result = invoke(["mirror", str(source), "-o", str(tmp_path / "m.toml")])
    assert result.exit_code == 2 and "no mirror declared for 'l_elbow', 'r_elbow', 'waist'" in result.stderr
    assert not (tmp_path / "m.toml").exists()


def test_a_sequence_plays_a_part_mirrored(tmp_path: Path) -> None:
    copy_files(tmp_path, HEX, "robot.toml", "tripod.toml", "stand-up.toml", "hexapod.urdf")
    (tmp_path / "kick.toml").write_text(
        '[motion]\nname = "both"\nrobot = "robot.toml"\n\n[[sequence]]\nmotion = "tripod.toml"\n\n'
        '[[sequence]]\nmotion = "tripod.toml"\nmirror = true\n',
        encoding="utf-8",
    )
    both = mk.load_motion(tmp_path / "kick.toml")
    tripod = mk.load_motion(TRIPOD).curve()
    t = np.linspace(0.0, 1.2, 601)
    curve = both.curve()
    assert np.abs(curve(t) - tripod(t)).max() < 1e-12  # the first part as it is
    last = curve.end_s - 1.2  # the second part, after the move into it: mirrored, half a stride on
    assert np.abs(curve(t + last) - tripod(t + 0.6)).max() < 1e-9
    result = invoke(["info", str(tmp_path / "kick.toml")])
    assert result.exit_code == 0, result.output


LAYERED = """[motion]
name = "ripple-and-sway"
robot = "robot.toml"
base = "ripple.toml"

[[layer]]
oscillator = {{ joints = ["coxa_lf", "coxa_rf"], amplitude_deg = {amplitude}, period_s = 1.2 }}

[[layer]]
motion = "tripod.toml"
mode = "override"
mask = ["tibia_lm"]
weight = 0.5
"""


def test_a_layered_file_composes_exactly_and_checks(tmp_path: Path) -> None:
    copy_files(tmp_path, HEX, *WALK)
    path = tmp_path / "sway.toml"
    path.write_text(LAYERED.format(amplitude=3.0), encoding="utf-8")
    loaded = mk.load_motion(path)
    base = cp.as_joint_curve(mk.load_motion(HEX / "ripple.toml"))
    tripod = cp.as_joint_curve(mk.load_motion(TRIPOD))
    expected = cp.compose(
        base,
        [
            cp.Layer(cp.oscillator(("coxa_lf", "coxa_rf"), math.radians(3.0), 1.2)),
            cp.Layer(tripod, "override", 0.5, ["tibia_lm"]),
        ],
    )
    assert loaded.curve().periodic and loaded.curve().duration_s == pytest.approx(3.6)
    t = np.linspace(0.0, base.curve.end_s, 4001)
    assert np.abs(loaded.curve()(t) - expected.curve(t)).max() < 1e-12
    check = invoke(["check", str(path)])
    assert check.exit_code == 0, check.output
    info = invoke(["info", str(path)])
    assert "base ripple.toml with 2 layer(s)" in info.stdout and "override on tibia_lm, weight 0.5" in info.stdout


def test_a_layer_that_breaks_a_limit_is_named_by_check(tmp_path: Path) -> None:
    copy_files(tmp_path, HEX, *WALK)
    path = tmp_path / "sway.toml"
    path.write_text(LAYERED.format(amplitude=60.0), encoding="utf-8")  # past the coxa's 60 deg
    check = invoke(["check", str(path)])
    assert check.exit_code == 1, check.output
    assert "the first layer that breaks a limit: [[layer]] 0 (oscillator)" in check.output


def test_crossfade_writes_a_sequence_that_blends_c2_into_the_second_motion(tmp_path: Path) -> None:
    copy_files(tmp_path, HEX, "robot.toml", "stand-up.toml", "sit-down.toml", "hexapod.urdf")
    out = tmp_path / "out" / "fade.toml"
    out.parent.mkdir()
    result = invoke(
        [
            "crossfade",
            str(tmp_path / "stand-up.toml"),
            str(tmp_path / "sit-down.toml"),
            "--overlap",
            "0.4",
            "-o",
            str(out),
        ]
    )
    assert result.exit_code == 0, result.output
    faded = mk.load_motion(out).curve()
    stand, sit = (cp.as_joint_curve(mk.load_motion(tmp_path / n)) for n in ("stand-up.toml", "sit-down.toml"))
    expected = cp.crossfade(stand, sit, 0.4).curve
    assert faded.end_s == pytest.approx(expected.end_s)
    t = np.linspace(0.0, expected.end_s, 2001)
    assert np.abs(faded(t) - expected(t)).max() < 1e-12
    assert "crossfade_s = 0.4" in out.read_text(encoding="utf-8")


def test_blend_writes_a_layered_file_that_is_the_fixed_mix(tmp_path: Path) -> None:
    copy_files(tmp_path, HEX, "robot.toml", "stand-up.toml", "sit-down.toml", "hexapod.urdf")
    out = tmp_path / "blend.toml"
    stand, sit = tmp_path / "stand-up.toml", tmp_path / "sit-down.toml"
    result = invoke(["blend", str(stand), str(sit), "--weight", "0.3", "-o", str(out)])
    assert result.exit_code == 0, result.output
    expected = cp.blend(mk.load_motion(stand), mk.load_motion(sit), 0.3).curve
    blended = mk.load_motion(out).curve()
    t = np.linspace(0.0, expected.end_s, 1001)
    assert np.abs(blended(t) - expected(t)).max() < 1e-12
    one_leg = tmp_path / "one-leg.toml"
    one_leg.write_text(
        '[motion]\nname = "lift"\nrobot = "robot.toml"\njoints = ["femur_lf"]\n\n'
        "[[keyframe]]\nt_s = 0.0\npose_deg = [0.0]\n\n[[keyframe]]\nt_s = 1.0\npose_deg = [10.0]\n",
        encoding="utf-8",
    )
    refused = invoke(["blend", str(stand), str(one_leg), "-o", str(out)])
    assert refused.exit_code == 2 and "a blend mixes motions of the same joints" in refused.output


@pytest.mark.parametrize(
    ("parts", "message"),
    [
        ('motion = "stand-up.toml"\ncrossfade_s = 0.3', "the first part has none"),
        (
            'motion = "stand-up.toml"\n\n[[sequence]]\nmotion = "sit-down.toml"\ncrossfade_s = 0.3\ntransition_s = 1.0',
            "not both",
        ),
        (
            'motion = "stand-up.toml"\n\n[[sequence]]\nmotion = "sit-down.toml"\ncrossfade_s = 99.0',
            "is longer than a motion it joins",
        ),
    ],
)
def test_bad_crossfades_in_a_sequence_are_one_line(tmp_path: Path, parts: str, message: str) -> None:
    copy_files(tmp_path, HEX, "robot.toml", "stand-up.toml", "sit-down.toml", "hexapod.urdf")
    path = tmp_path / "s.toml"
    path.write_text(f'[motion]\nname = "s"\nrobot = "robot.toml"\n\n[[sequence]]\n{parts}\n', encoding="utf-8")
    result = invoke(["check", str(path)])
    assert result.exit_code == 2 and message in result.stderr, result.output
    assert len(result.stderr.strip().splitlines()) == 1


def test_layer_writes_a_layered_file_equal_to_the_composition(tmp_path: Path) -> None:
    copy_files(tmp_path, HEX, *WALK)
    out = tmp_path / "layered.toml"
    result = invoke(
        [
            "layer",
            str(tmp_path / "ripple.toml"),
            str(tmp_path / "tripod.toml"),
            "--mode",
            "override",
            "--mask",
            "tibia_lm,tibia_rm",
            "--weight",
            "0.25",
            "-o",
            str(out),
        ]
    )
    assert result.exit_code == 0, result.output
    expected = cp.override(
        mk.load_motion(HEX / "ripple.toml"), mk.load_motion(TRIPOD), mask=["tibia_lm", "tibia_rm"], weight=0.25
    )
    t = np.linspace(0.0, 3.6, 1801)
    assert np.abs(mk.load_motion(out).curve()(t) - expected.curve(t)).max() < 1e-12
    refused = invoke(
        ["layer", str(tmp_path / "ripple.toml"), str(tmp_path / "tripod.toml"), "--fade-in", "0.2", "-o", str(out)]
    )
    assert refused.exit_code == 2 and "--fade-in and --fade-out go with --mode override" in refused.stderr


def test_plot_draws_a_layered_motion_with_its_base_and_each_layers_stage(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from motionkit.plot import layer_stages

    copy_files(tmp_path, HEX, *WALK)
    path = tmp_path / "sway.toml"
    path.write_text(LAYERED.format(amplitude=3.0), encoding="utf-8")
    loaded = mk.load_motion(path)
    stages = layer_stages(loaded)
    assert [label for label, _ in stages] == ["the base", "+ [[layer]] 0 (oscillator)"]
    t = np.linspace(0.0, 3.6, 721)
    assert np.array_equal(stages[0][1](t), mk.load_motion(HEX / "ripple.toml").curve()(t))
    assert layer_stages(mk.load_motion(TRIPOD)) == []
    out = tmp_path / "sway.png"
    result = invoke(["plot", str(path), "--joints", "coxa_lf", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_retime_traverses_a_layered_motions_composition_on_its_limits(tmp_path: Path) -> None:
    """A layered file retimed: its layers as they were and a [timing] table, written in another
    folder (the paths it names rewritten), that checks, plots and retimes again to itself."""
    copy_files(tmp_path, HEX, *WALK)
    path = tmp_path / "sway.toml"
    path.write_text(LAYERED.format(amplitude=3.0), encoding="utf-8")
    before = mk.load_motion(path)
    out = tmp_path / "elsewhere" / "sway-retimed.toml"
    out.parent.mkdir()
    result = invoke(["retime", str(path), "-o", str(out)])
    assert result.exit_code == 0, result.output
    after = mk.load_motion(out)
    assert after.timing is not None and len(after.layers) == len(before.layers)
    assert mk.check_limits(after.curve(), after.limits).ok
    assert not mk.check_limits(before.curve(), before.limits).ok or after.duration_s <= before.duration_s
    t_table, s_table = after.timing  # the same poses, on the new timing
    assert np.allclose(after.curve()(t_table), before.curve()(s_table), atol=1e-9)
    assert invoke(["check", str(out)]).exit_code == 0
    again = tmp_path / "again.toml"
    assert invoke(["retime", str(out), "-o", str(again)]).exit_code == 0
    assert math.isclose(mk.load_motion(again).duration_s, after.duration_s, rel_tol=1e-6)


@given(st.integers(0, 2**32 - 1), st.sampled_from([0.5, 0.1, 0.01]), st.booleans())
def test_reduced_keyframes_pass_within_their_tolerance_of_every_sample(
    seed: int, tolerance_deg: float, loop: bool
) -> None:
    from motionkit.families.reduction import reduce_keyframes

    rng = np.random.default_rng(seed)
    period = 4.0
    t = np.arange(0.0, period, 0.01)
    amplitude, phase = rng.uniform(0.1, 0.6, (3, 1, 2)), rng.uniform(0.0, 6.0, (3, 1, 2))
    harmonic = np.arange(1, 4)[:, None, None]
    poses = (amplitude * np.sin(2 * np.pi * harmonic * t[None, :, None] / period + phase)).sum(axis=0)  # a smooth loop
    if not loop:
        t, poses = t[:300], poses[:300]
    tolerance = math.radians(tolerance_deg)
    kept = reduce_keyframes(t, poses, tolerance, "natural", loop, period if loop else None)
    curve = mk.interpolate(t[kept], poses[kept], "natural", periodic=loop, period_s=period if loop else None)
    assert np.abs(curve(t) - poses).max() <= tolerance
    assert kept.size < t.size // 4  # a smooth recording needs few of its samples


def test_import_csv_keeps_the_rows_a_dense_recording_needs(tmp_path: Path) -> None:
    scan = mk.load_motion(HEX.parent / "pan-tilt" / "scan.toml")
    t = np.arange(0.0, 8.0, 0.02)
    rows = np.degrees(scan.curve()(t))
    csv = tmp_path / "recorded.csv"
    csv.write_text(
        "t_s,pan,tilt\n" + "".join(f"{a:.4f},{p:.6f},{q:.6f}\n" for a, (p, q) in zip(t, rows, strict=True)),
        encoding="utf-8",
    )
    out = tmp_path / "reduced.toml"
    robot = HEX.parent / "pan-tilt" / "robot.toml"
    result = invoke(
        ["import", "csv", str(csv), "--robot", str(robot), "-o", str(out), "--period", "8", "--tolerance-deg", "0.5"]
    )
    assert result.exit_code == 0, result.output
    reduced = mk.load_motion(out)
    kept = int(result.stdout.split(": ")[1].split(" of ")[0])
    assert (
        kept == reduced.times_s.size
        and kept < 40
        and f"{kept} of 400 rows as keyframes, within 0.5 deg" in result.stdout
    )
    assert np.abs(np.degrees(reduced.curve()(t)) - rows).max() <= 0.5
    assert invoke(["check", str(out)]).exit_code == 0


@pytest.mark.parametrize("robot_file", ["hexapod/robot.toml", "bioloid-gp/robot.toml"])
def test_a_shipped_robots_declared_mirror_reflects_its_urdf(robot_file: str) -> None:
    """Each declared pair, its angles swapped (and negated where the pair flips), moves its
    links as the other side's mirror image moves (the URDF's forward kinematics, reflected
    across the plane between the sides): so ``mirror`` of a motion is its mirror image."""
    from motionkit.kinematics import link_frames, load_urdf

    robot = mk.load_robot(mk.shipped(robot_file))
    assert robot.urdf is not None
    description = load_urdf(robot.urdf)
    mirroring = robot.mirroring()
    rest = {n: 0.0 for n in robot.names}
    zero = link_frames(description, rest)
    pairs = [(a, b) for a, b in mirroring.partner.items() if a < b]
    child = {j.name: j.child for j in description.joints}
    a0, b0 = zero[child[pairs[0][0]]][0, :3, 3], zero[child[pairs[0][1]]][0, :3, 3]
    axis = int(np.argmax(np.abs(a0 - b0)))  # the axis across which the two sides lie
    reflect = np.eye(4)
    reflect[axis, axis] = -1.0
    rng = np.random.default_rng(1)
    for a, b in pairs:
        sign = -1.0 if mirroring.flips[a] else 1.0
        qa, qb = rng.uniform(-0.6, 0.6, 2)
        posed = link_frames(description, {**rest, a: qa, b: qb})
        mirrored = link_frames(description, {**rest, a: sign * qb, b: sign * qa})
        for one, other in ((a, b), (b, a)):
            moved = reflect @ (posed[child[one]][0] @ np.linalg.inv(zero[child[one]][0])) @ reflect
            seen = mirrored[child[other]][0] @ np.linalg.inv(zero[child[other]][0])
            np.testing.assert_allclose(moved, seen, atol=1e-4, err_msg=f"{a} / {b}")
