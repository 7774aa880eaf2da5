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


def motion_file(
    folder: Path, method: str, eases: dict[int, str], extra: dict[int, str] | None = None, loop_s: float | None = None
) -> Path:
    lines = ["[motion]", 'name = "nod"', f'robot = "{PAN_TILT}"', f'method = "{method}"']
    lines += ["loop = true", f"period_s = {loop_s}", ""] if loop_s is not None else [""]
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
        ("lagrange", {1: "minjerk"}, None, "ease is an option of natural, clamped, not-a-knot, hermite, quintic"),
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


LOCAL = ["catmull-rom", "kochanek-bartels", "bezier", "monotone"]


@pytest.mark.parametrize("method", LOCAL)
def test_local_families_ease_a_key_and_keep_their_own_segments_elsewhere(tmp_path: Path, method: str) -> None:
    """A local family's run keeps the family's own segments; only those that meet an eased
    segment are rebuilt, with the tangent 0 at that key (C1 there)."""
    curve = mk.load_motion(motion_file(tmp_path, method, {0: "cartoon"})).curve()
    own = mk.load_motion(motion_file(tmp_path, method, {})).curve()
    s = shape("cartoon").time_scaled(0.6)
    u = np.linspace(0.0, 0.6, 61)
    assert np.allclose(curve(u), np.radians([30.0, 10.0])[None, :] * s(u), atol=1e-12)
    for t, pose in KEYS:
        assert np.allclose(curve(t)[0], np.radians(pose), atol=1e-12)
    assert np.allclose(curve.evaluate([0.6 - 1e-9, 0.6 + 1e-9])[1], 0.0, atol=1e-6)  # at rest on both sides
    later = np.linspace(1.4, 3.4, 201)  # past the rebuilt segment: the family's own curve
    assert np.allclose(curve(later), own(later), atol=1e-12)
    if method != "monotone":  # (monotone's own tangent at key 1, a peak of both joints, is 0 already)
        assert not np.allclose(curve(np.linspace(0.7, 1.3, 7)), own(np.linspace(0.7, 1.3, 7)))
    assert continuity_report(curve).overall >= 1


def test_bezier_handles_beside_an_eased_segment_must_sit_on_the_key(tmp_path: Path) -> None:
    handles = {
        k: f"handle_in_deg = [{p[0] - 2}, {p[1]}]\nhandle_out_deg = [{p[0] + 2}, {p[1]}]"
        for k, (_, p) in enumerate(KEYS)
    }
    eased = {k: h for k, h in handles.items()}
    eased[0] = "handle_in_deg = [-2.0, 0.0]"  # key 0's segment is eased: no handle_out
    eased[1] = "handle_out_deg = [32.0, 10.0]"  # its handle_in would shape the eased segment
    with pytest.raises(mk.ProfileError, match="keyframe 1: handle_out_deg must be its pose where an eased segment"):
        mk.load_motion(motion_file(tmp_path, "bezier", {0: "minjerk"}, eased))
    eased[1] = "handle_out_deg = [30.0, 10.0]"  # on the key: at rest
    curve = mk.load_motion(motion_file(tmp_path, "bezier", {0: "minjerk"}, eased)).curve()
    assert np.allclose(curve.evaluate([0.6 + 1e-9])[1], 0.0, atol=1e-6)
    eased[1] = "handle_in_deg = [28.0, 10.0]\nhandle_out_deg = [30.0, 10.0]"
    with pytest.raises(mk.ProfileError, match="keyframe 1: handle_in_deg shapes a segment that is eased"):
        mk.load_motion(motion_file(tmp_path, "bezier", {0: "minjerk"}, eased))


@pytest.mark.parametrize("method", ["natural", "quintic", "hermite", *LOCAL])
@pytest.mark.parametrize("eases", [{4: "minjerk"}, {2: "ease-in-out"}, {0: "cartoon", 3: "linear"}])
def test_a_loop_eases_its_keys_and_its_seam(tmp_path: Path, method: str, eases: dict[int, str]) -> None:
    """In a loop the last key's ease is the segment back to the first; a run may cross the
    seam ({2: ...}: the run from key 3 round to key 2), and stays as smooth there as elsewhere."""
    extra = {k: "velocity_deg_s = 0.0" for k in range(5)} if method == "hermite" else None
    path = motion_file(tmp_path, method, eases, extra, loop_s=4.2)
    curve = mk.load_motion(path).curve()
    assert curve.periodic and curve.start_s == 0.0 and math.isclose(curve.duration_s, 4.2)
    times = [t for t, _ in KEYS] + [4.2]
    poses = [p for _, p in KEYS] + [KEYS[0][1]]
    for k, ease in eases.items():
        t0, h = times[k], times[k + 1] - times[k]
        s = shape(ease).time_scaled(h)
        u = np.linspace(0.0, h, 41)
        expected = np.radians(poses[k]) + np.radians(np.subtract(poses[k + 1], poses[k]))[None, :] * s(u)
        assert np.allclose(curve(t0 + u), expected, atol=1e-12)
    for t, pose in KEYS:
        assert np.allclose(curve(t)[0], np.radians(pose), atol=1e-12)
    report = continuity_report(curve)
    assert report.periodic and report.overall >= 1  # the seam included
    seam = curve.evaluate([4.2 - 1e-9, 1e-9])  # wrapping: just before the seam and just after
    assert np.allclose(seam[0][0], seam[0][1], atol=1e-6) and np.allclose(seam[1][0], seam[1][1], atol=1e-5)
    if method == "natural" and 4 not in eases and 0 not in eases:  # a cubic run across the seam: C2 there too
        assert np.allclose(seam[2][0], seam[2][1], atol=1e-4)


def test_an_eased_loop_checks_and_plays(tmp_path: Path) -> None:
    path = motion_file(tmp_path, "natural", {2: "cartoon"}, loop_s=4.2)
    checked = invoke(["check", str(path)])
    assert checked.exit_code == 0, checked.output
    simulated = invoke(["simulate", str(path), "--loops", "2"])
    assert simulated.exit_code == 0, simulated.output


@pytest.mark.parametrize("loop_s", [None, 4.2])
def test_retime_keeps_the_eases_and_traverses_their_path_within_the_limits(
    tmp_path: Path, loop_s: float | None
) -> None:
    """An eased file is retimed along its own path (a [timing] table): a refit at new times
    would be the method's curve, without the eases. Retimed again, it stays as it is."""
    path = motion_file(tmp_path, "natural", {0: "cartoon", 2: "minjerk"}, loop_s=loop_s)
    before = mk.load_motion(path)
    out = tmp_path / "retimed.toml"
    result = invoke(["retime", str(path), "-o", str(out)])
    assert result.exit_code == 0, result.output
    after = mk.load_motion(out)
    assert after.eased and after.timing is not None
    assert mk.check_limits(after.curve(), after.limits).ok
    assert after.duration_s < before.duration_s  # the pan-tilt's limits allow it faster
    for k, t in enumerate(after.reached_s):  # each key is reached, at the time the table says
        assert np.allclose(after.curve()(t)[0], before.poses_rad[k], atol=1e-9)
    # the same path: every pose the retimed motion passes through is one the eased path has
    t_table, s_table = after.timing
    assert np.allclose(after.curve()(t_table), before.curve()(s_table), atol=1e-9)
    again = tmp_path / "again.toml"
    assert invoke(["retime", str(out), "-o", str(again)]).exit_code == 0
    assert math.isclose(mk.load_motion(again).duration_s, after.duration_s, rel_tol=1e-6)


def test_retime_refuses_a_held_key_whatever_the_timing(tmp_path: Path) -> None:
    path = motion_file(tmp_path, "natural", {1: "hold"})
    result = invoke(["retime", str(path), "-o", str(tmp_path / "out.toml")])
    assert result.exit_code != 0 and "unbounded whatever the timing" in result.output
    assert not (tmp_path / "out.toml").exists()
