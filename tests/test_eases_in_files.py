"""Per-keyframe eases in motion files: a segment eased from rest to rest (or held), the runs of
the file's method between, at rest where they meet one; through the real loader and CLI."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.continuity import continuity_report
from motionkit.eases import shape
from tests.clirun import invoke
from tests.paths import PAN_TILT

KEYS = [(0.0, [0.0, 0.0]), (0.6, [30.0, 10.0]), (1.4, [10.0, -10.0]), (2.4, [-20.0, 5.0]), (3.4, [0.0, 0.0])]


def motion_file(folder: Path, method: str, eases: dict[int, str], extra: dict[int, str] | None = None) -> Path:
    lines = ["[motion]", 'name = "nod"', f'robot = "{PAN_TILT}"', f'method = "{method}"', ""]
    for k, (t, pose) in enumerate(KEYS):
        lines += ["[[keyframe]]", f"t_s = {t}", f"pose_deg = {pose}"]
        if k in eases:
            lines.append(f'ease = "{eases[k]}"')
        if extra and k in extra:
            lines.append(extra[k])
        lines.append("")
    path = folder / "nod.toml"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


@pytest.mark.parametrize("method", ["natural", "clamped", "not-a-knot", "quintic", "linear"])
@pytest.mark.parametrize("ease", ["minjerk", "linear", "ease-in-out", "cartoon"])
def test_an_eased_key_makes_its_segment_that_ease_and_the_runs_beside_it_meet_it_at_rest(
    tmp_path: Path, method: str, ease: str
) -> None:
    curve = mk.load_motion(motion_file(tmp_path, method, {0: ease, 3: "minjerk"})).curve()
    s = shape(ease).time_scaled(0.6)
    u = np.linspace(0.0, 0.6, 61)
    expected = np.radians([30.0, 10.0])[None, :] * s(u)
    assert np.allclose(curve(u), expected, atol=1e-12)  # the segment is the ease, exactly
    for t in KEYS:  # every key's pose is reached
        assert np.allclose(curve(t[0])[0], np.radians(t[1]), atol=1e-12)
    for key_t in (0.6, 2.4):  # where a run meets an eased segment, both are at rest (a linear run never is)
        sides = curve.evaluate([key_t - 1e-9, key_t + 1e-9])[1]
        assert np.allclose(sides[0 if key_t == 0.6 else 1] if method == "linear" else sides, 0.0, atol=1e-6)
    report = continuity_report(curve)
    assert report.overall >= (0 if method == "linear" else 1)  # never a jump, and C1 unless linear


def test_quintic_runs_meet_an_eased_segment_in_acceleration_too(tmp_path: Path) -> None:
    curve = mk.load_motion(motion_file(tmp_path, "quintic", {0: "minjerk", 3: "ease-in-out"})).curve()
    assert continuity_report(curve).overall == 2


def test_a_hold_key_is_a_step_the_check_reports_and_play_refuses(tmp_path: Path) -> None:
    path = motion_file(tmp_path, "natural", {0: "hold"})
    curve = mk.load_motion(path).curve()
    assert np.all(curve(np.linspace(0.0, 0.599, 50)) == 0.0)  # key 0's pose held...
    assert np.allclose(curve(0.6)[0], np.radians([30.0, 10.0]))  # ...then key 1's
    checked = invoke(["check", str(path)])
    assert checked.exit_code == 1 and "velocity inf deg/s at t=0.6000 s" in checked.output
    played = invoke(["play", str(path)])
    assert played.exit_code == 1 and "nothing was sent" in played.output


@pytest.mark.parametrize(
    ("method", "eases", "extra", "message"),
    [
        ("natural", {4: "minjerk"}, None, "ease on the last keyframe"),
        ("natural", {1: "smooth"}, None, "ease 'smooth' is not one of minjerk, linear, ease-in-out, cartoon, hold"),
        ("catmull-rom", {1: "minjerk"}, None, "ease is an option of natural, clamped, not-a-knot, hermite, quintic"),
        (
            "hermite",
            {1: "minjerk"},
            {k: "velocity_deg_s = 20.0" for k in range(5)},
            "keyframe 1: velocity_deg_s must be 0 where an eased segment begins or ends",
        ),
    ],
)
def test_bad_eases_are_refused_with_the_keyframe_and_why(
    tmp_path: Path, method: str, eases: dict[int, str], extra: dict[int, str] | None, message: str
) -> None:
    path = motion_file(tmp_path, method, eases, extra)
    with pytest.raises(mk.ProfileError, match=message.replace("(", r"\(")):
        mk.load_motion(path)
    result = invoke(["check", str(path)])
    assert result.exit_code == 2 and message in result.output


def test_mirror_keeps_each_keys_ease(tmp_path: Path) -> None:
    path = motion_file(tmp_path, "natural", {0: "cartoon", 3: "minjerk"})
    out = tmp_path / "mirrored.toml"
    assert invoke(["mirror", str(path), "-o", str(out)]).exit_code == 0
    mirrored = mk.load_motion(out).curve()
    original = mk.load_motion(path).curve()
    t = np.linspace(0.0, 3.4, 341)
    assert np.allclose(mirrored(t)[:, 0], -original(t)[:, 0], atol=1e-12)  # the pan flips; eased alike
    assert math.isclose(mirrored.duration_s, original.duration_s)
