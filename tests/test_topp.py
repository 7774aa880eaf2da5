"""The time-optimal path retimer: exact, through every keyframe in order, deterministic, and
close to TOPP-RA's optimum of the same path (toppra, a test-only dependency)."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import motionkit as mk
from motionkit.profiles import Motion
from motionkit.topp import compose, path_time, retime_path
from tests.clirun import run
from tests.paths import BIOLOID, PROFILES, SHARED_DATA
from tests.strategies import Case, cases
from tests.test_retime import limits_for


@settings(max_examples=25)
@given(case=cases(max_knots=12, max_joints=6, spread=5.0), method=st.sampled_from(["natural", "clamped", "quintic"]))
def test_the_retimed_path_passes_the_exact_check_through_every_keyframe_in_order(case: Case, method: str) -> None:
    limits = limits_for(case.poses_rad.shape[1], jerk=method != "quintic")
    limits = mk.JointLimits(np.full(limits.joints, -50.0), np.full(limits.joints, 50.0), *_rates(limits))
    curve = mk.interpolate(case.times_s, case.poses_rad, method, **case.kwargs)
    result = retime_path(curve, limits)
    assert result.report.ok and mk.check_limits(result.curve, limits).ok
    at = result.breakpoint_times_s
    assert at.size == curve.segments + 1 and np.all(np.diff(at) > 0)
    assert np.abs(result.curve(at) - curve(curve.breakpoints_s)).max() <= 1e-9  # every keyframe, in order
    again = retime_path(curve, limits)
    assert np.array_equal(again.curve.coeffs, result.curve.coeffs)  # deterministic
    rebuilt = compose(curve, path_time(result.table_t_s, result.table_path_s, curve.periodic), curve.periodic)
    assert np.array_equal(rebuilt.coeffs, result.curve.coeffs)  # what a file's table rebuilds
    if case.periodic:
        assert result.curve.periodic
        report = mk.continuity_report(result.curve)
        assert report.overall == 2  # C2, the seam too
    else:
        start, end = result.curve.evaluate(np.array([result.curve.start_s, result.curve.end_s]), (1,))[0]
        assert np.abs(start).max() <= 1e-9 and np.abs(end).max() <= 1e-9  # from rest to rest


def _rates(limits: mk.JointLimits) -> tuple[object, ...]:
    return (limits.max_velocity_rad_s, limits.max_acceleration_rad_s2, limits.max_jerk_rad_s3)


def workload(seed: int) -> tuple[np.ndarray, np.ndarray, mk.JointLimits]:
    """The issue's workload: 5-11 keyframes, 2-6 joints, velocity and acceleration limits."""
    rng = np.random.default_rng(seed)
    n, joints = int(rng.integers(5, 12)), int(rng.integers(2, 7))
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 1.0, n - 1))])
    poses = rng.uniform(-1.0, 1.0, (n, joints))
    limits = mk.JointLimits(
        np.full(joints, -10.0), np.full(joints, 10.0), rng.uniform(0.5, 2.0, joints), rng.uniform(1.0, 5.0, joints)
    )
    return times, poses, limits


def toppra_duration(times: np.ndarray, poses: np.ndarray, limits: mk.JointLimits) -> float:
    """TOPP-RA's time-optimal duration of the clamped spline path (interpolation scheme, 800 steps)."""
    ta = pytest.importorskip("toppra")
    import toppra.algorithm as algorithm
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    v, a = limits.max_velocity_rad_s, limits.max_acceleration_rad_s2
    path = ta.SplineInterpolator(times, poses, bc_type="clamped")
    problem = algorithm.TOPPRA(
        [
            constraint.JointVelocityConstraint(np.vstack([-v, v]).T),
            constraint.JointAccelerationConstraint(
                np.vstack([-a, a]).T, discretization_scheme=constraint.DiscretizationType.Interpolation
            ),
        ],
        path,
        gridpoints=np.linspace(0.0, times[-1], 801),
        parametrizer="ParametrizeConstAccel",
    )
    return float(problem.compute_trajectory(0, 0).duration)


@pytest.mark.parametrize("seed", range(12))
def test_the_retimed_path_is_within_1_15_of_toppra_on_the_same_clamped_path(seed: int) -> None:
    times, poses, limits = workload(seed)
    optimum = toppra_duration(times, poses, limits)
    result = retime_path(mk.interpolate(times, poses, "clamped"), limits)
    assert result.report.ok
    assert result.curve.duration_s <= 1.15 * optimum, (result.curve.duration_s, optimum)
    assert result.curve.duration_s >= 0.98 * optimum  # not faster than the optimum (its grid aside)


# ------------------------------------------------------------------ motion files and the CLI
SHIPPED = sorted(p for p in PROFILES.glob("*/*.toml") if p.name != "robot.toml")
# retime works on keyframes and sequences; a layered motion is refused (its parts are retimed)
RETIMABLE = [p for p in SHIPPED if "[[layer]]" not in p.read_text(encoding="utf-8")]


@pytest.mark.parametrize("source", RETIMABLE, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_shipped_profile_retimes_to_a_file_that_passes_check(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, source: Path
) -> None:
    out = tmp_path / ("out.sequence.toml" if "[[sequence]]" in source.read_text(encoding="utf-8") else "out.toml")
    code, _, err = run(capsys, "retime", str(source), "-o", str(out))
    assert code == 0, err
    assert "Traceback" not in err
    code, _, err = run(capsys, "check", str(out))
    assert code == 0, err
    written, original = mk.load_motion(out), mk.load_motion(source)
    assert (
        written.duration_s <= original.duration_s * (1 + 1e-9)
        or not mk.check_limits(original.curve(), original.limits).ok
    )


def test_a_timing_table_loads_back_to_the_same_curve(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    source = PROFILES / "arm" / "pick-and-place.toml"  # quintic keyframes with given velocities
    motion = mk.load_motion(source)
    assert isinstance(motion, Motion)
    result = mk.fit_to_limits(motion.times_s, motion.poses_rad, motion.limits, motion.method, **motion.options)
    assert result.timing is not None
    out = tmp_path / "fast.toml"
    assert run(capsys, "retime", str(source), "-o", str(out))[0] == 0
    again = mk.load_motion(out)
    assert isinstance(again, Motion) and again.timing is not None
    assert np.array_equal(again.curve().coeffs, result.curve.coeffs)
    assert np.array_equal(again.curve().breakpoints_s, result.curve.breakpoints_s)
    assert np.allclose(again.reached_s, result.times_s, rtol=0, atol=0)
    assert np.abs(again.curve()(again.reached_s) - motion.poses_rad).max() <= 1e-9


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("t_s = [0.0, 1.0, 2.0]\npath_s = [0.0, 10.5]", "t_s has 3 values and path_s 2"),
        ("t_s = [0.0, 1.0]\npath_s = [0.0, 0.5]", "path_s must run from the first keyframe's t_s"),
        ("t_s = [0.0, 0.0]\npath_s = [0.0, 10.5]", "t_s\\[1\\] is not 1e-06 s or more after t_s\\[0\\]"),
        ("t_s = [0.0, nan]\npath_s = [0.0, 10.5]", "t_s is nan; numbers must be finite"),
        ("t_s = 1.0\npath_s = [0.0, 10.5]", "t_s must be an array of at least 2 numbers"),
        ("t_s = [0.0, 1.0]\npath_s = [0.0, 10.5]\nspeed = 2", "unknown key 'speed' in \\[timing\\]"),
    ],
)
def test_a_malformed_timing_table_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, table: str, message: str
) -> None:
    source = PROFILES / "arm" / "pick-and-place.toml"
    path = tmp_path / "timed.toml"
    text = source.read_text(encoding="utf-8").replace('"robot.toml"', f'"{source.parent / "robot.toml"}"')
    path.write_text(text + "\n[timing]\n" + table + "\n", encoding="utf-8")
    code, _, err = run(capsys, "check", str(path))
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert re.search(message, err), err


# Every broken motion is a run of about two minutes here; the suite takes every 5th keyframe
# motion and every 12th sequence, MOTIONKIT_PREMIUM_ALL=1 all of them.
EVERY = (1, 1) if os.environ.get("MOTIONKIT_PREMIUM_ALL") else (5, 12)


@pytest.mark.skipif(not (SHARED_DATA / "mtn").is_dir(), reason="shared/data is not beside this checkout")
def test_every_imported_premium_motion_that_breaks_its_limits_retimes_to_a_passing_file(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    source = SHARED_DATA / "mtn" / "bio_prm_humanoidtypea_en.mtn"
    imported = tmp_path / "imported"
    assert run(capsys, "import", "mtn", str(source), "--robot", str(BIOLOID), "--out", str(imported))[0] == 0
    broken: dict[bool, list[Path]] = {False: [], True: []}  # by whether it is a sequence
    for path in sorted(imported.glob("*.toml")):
        motion = mk.load_motion(path)
        if not mk.check_limits(motion.curve(), motion.limits).ok:
            broken[path.name.endswith(".sequence.toml")].append(path)
    assert len(broken[False]) + len(broken[True]) >= 300  # of 328, nearly all break the AX-12A's limits
    chosen = broken[False][:: EVERY[0]] + broken[True][:: EVERY[1]]
    for path in chosen:
        out = tmp_path / "retimed" / path.name
        out.parent.mkdir(exist_ok=True)
        code, _, err = run(capsys, "retime", str(path), "-o", str(out))
        assert code == 0, (path.name, err)
        assert run(capsys, "check", str(out))[0] == 0, path.name


def test_retime_plot_draws_before_and_after(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    image = tmp_path / "retimed.png"
    code, _, err = run(
        capsys,
        "retime",
        str(PROFILES / "pan-tilt" / "scan.toml"),
        "-o",
        str(tmp_path / "fast.toml"),
        "--plot",
        str(image),
    )
    assert code == 0, err
    assert image.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "limit reached, keyframe to keyframe: 0-1 " in err
    assert "is written as .png" in run(capsys, "retime", str(PROFILES / "pan-tilt" / "scan.toml"), "--plot", "x.txt")[2]


def test_bench_retime_reports_the_ratio_to_toppra(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("toppra")
    code, out, err = run(
        capsys, "bench", "retime", "--motions", "3", "--robot", str(PROFILES / "hexapod" / "robot.toml")
    )
    assert code in (0, 1), err  # 1 only if a target is missed; the figures are what this test reads
    assert "ours / TOPP-RA's optimum: median" in out and "60 keyframes x 18 joints" in out
    ratios = [float(line.split()[6]) for line in out.splitlines()[1:4]]
    assert all(0.98 <= r <= 1.15 for r in ratios), out


def test_retime_says_what_time_cannot_cure_in_degrees_and_the_files_keys(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    robot = PROFILES / "pan-tilt" / "robot.toml"
    keys = "".join(f"[[keyframe]]\nt_s = {t}\npose_deg = [0.0, {p}]\n\n" for t, p in ((0, 0), (1, 44), (2, 44), (3, 0)))
    path = tmp_path / "over.toml"
    path.write_text(f'[motion]\nname = "over"\nrobot = "{robot}"\nmethod = "natural"\n\n{keys}', encoding="utf-8")
    code, _, err = run(capsys, "retime", str(path), "-o", str(tmp_path / "out.toml"))
    assert code == 1
    assert err.strip().splitlines() == [
        f"motionkit: {path}: joint tilt: position 50.6 deg at t=1.500 s, beyond its limit 45 deg (min_deg/max_deg "
        "in robot.toml); time cannot cure a position overshoot: use method 'monotone' (never overshoots) or move "
        "the keyframe"
    ]
    assert not (tmp_path / "out.toml").exists()
