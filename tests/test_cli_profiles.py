"""The profile commands: check, info, export, retime, plot, import; exit codes and output."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from tests.clirun import invoke
from tests.paths import ROOT

TRIPOD = ROOT / "profiles" / "hexapod" / "tripod.toml"
MALFORMED = Path(__file__).parent / "data" / "malformed"


def fast_copy(tmp_path: Path, factor: float = 0.5) -> Path:
    """The tripod gait, too fast for its limits."""
    (tmp_path / "robot.toml").write_text((TRIPOD.parent / "robot.toml").read_text(encoding="utf-8"), encoding="utf-8")
    text = TRIPOD.read_text(encoding="utf-8").replace("period_s = 1.2", f"period_s = {1.2 * factor}")
    for k in range(1, 4):
        text = text.replace(f"t_s = {k * 0.3:.1f}\n", f"t_s = {k * 0.3 * factor!r}\n")
    path = tmp_path / "fast.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_check_passes_a_shipped_gait() -> None:
    result = invoke(["check", str(TRIPOD)])
    assert result.exit_code == 0, result.output
    assert "continuity: C2 at all 4 knots (seam included)" in result.output
    assert "OK: every joint stays within" in result.output


def test_check_json_has_the_documented_fields() -> None:
    result = invoke(["check", str(TRIPOD), "--json"])
    doc = json.loads(result.stdout)
    assert doc["ok"] is True and doc["duration_s"] == pytest.approx(1.2)
    assert {
        "name",
        "min_position_deg",
        "max_position_deg",
        "max_abs_velocity_deg_s",
        "max_abs_acceleration_deg_s2",
    } <= set(doc["joints"][0])
    assert doc["violations"] == []
    assert [k["class"] for k in doc["continuity"]] == ["C2"] * 4 and doc["continuity"][-1]["seam"]


def test_check_exits_1_on_a_limit_and_names_it(tmp_path: Path) -> None:
    result = invoke(["check", str(fast_copy(tmp_path)), "--json"])
    assert result.exit_code == 1
    doc = json.loads(result.stdout)
    assert not doc["ok"]
    first = doc["violations"][0]
    assert set(first) == {"joint", "quantity", "t_s", "value", "limit", "unit"}
    assert first["quantity"] in ("velocity", "acceleration") and first["value"] > first["limit"]


@pytest.mark.parametrize(
    "name", ["motion-times-not-increasing.toml", "motion-not-toml.toml", "motion-missing-robot.toml"]
)
def test_check_exits_2_on_a_malformed_file_with_one_line(name: str) -> None:
    result = invoke(["check", str(MALFORMED / name)])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert result.stderr.count("\n") == 1 and name in result.stderr


def test_check_of_a_missing_file_exits_2() -> None:
    result = invoke(["check", "no/such/motion.toml"])
    assert result.exit_code == 2 and "motion file not found" in result.stderr


def test_info_on_a_robot_and_on_a_motion() -> None:
    robot = invoke(["info", str(TRIPOD.parent / "robot.toml")])
    assert robot.exit_code == 0 and "robot 'hexapod', 18 joints, Protocol 2.0 at 1000000 baud" in robot.output
    assert "femur_rf" in robot.output and "XL430-W250" in robot.output
    motion = invoke(["info", str(TRIPOD)])
    assert motion.exit_code == 0 and "method natural, 4 keyframes, loop, period 1.2 s" in motion.output
    sequence = invoke(["info", str(TRIPOD.parent / "walk.toml")])
    assert "tripod.toml x4" in sequence.output


def test_export_csv_columns_and_rows() -> None:
    result = invoke(["export", str(TRIPOD), "--rate", "100", "--loops", "2", "--derivatives"])
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    header = lines[0].split(",")
    assert header[:3] == ["t_s", "coxa_lf_deg", "femur_lf_deg"]
    assert "coxa_lf_deg_s" in header and header[-1] == "tibia_rb_deg_s2" and len(header) == 1 + 3 * 18
    assert len(lines) == 1 + 241
    first, last = np.array(lines[1].split(","), float), np.array(lines[-1].split(","), float)
    assert last[0] == pytest.approx(2.4) and np.allclose(first[1:19], last[1:19], atol=1e-6)


def test_export_npz(tmp_path: Path) -> None:
    out = tmp_path / "tripod.npz"
    result = invoke(["export", str(TRIPOD), "--rate", "50", "-o", str(out)])
    assert result.exit_code == 0, result.output
    data = np.load(out)
    assert data["t_s"].size == 61 and data["coxa_lf_deg"][0] == pytest.approx(15.0)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--rate", "0"], "0 is outside 0 < x <= 100000 Hz"),
        (["--rate", "10", "-o", "x.txt"], "--output must end in .csv or .npz"),
    ],
)
def test_export_refuses_bad_arguments(args: list[str], message: str) -> None:
    result = invoke(["export", str(TRIPOD), *args])
    assert result.exit_code == 2 and message in result.stderr


def test_export_loops_need_a_loop() -> None:
    result = invoke(["export", str(TRIPOD.parent / "stand-up.toml"), "--rate", "10", "--loops", "3"])
    assert result.exit_code == 2 and "needs a looping motion" in result.stderr


def test_retime_writes_a_motion_that_passes(tmp_path: Path) -> None:
    fast = fast_copy(tmp_path)
    out = tmp_path / "sub" / "retimed.toml"
    out.parent.mkdir()
    result = invoke(["retime", str(fast), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "0.6 s ->" in result.stderr and "lower bound" in result.stderr
    text = out.read_text(encoding="utf-8")
    assert "# Retimed by `motionkit retime`" in text and "[timing]" in text  # the path on a new timing
    assert 'robot = "../robot.toml"' in text
    check = invoke(["check", str(out)])
    assert check.exit_code == 0, check.output


def test_retime_refuses_a_sequence() -> None:
    result = invoke(["retime", str(TRIPOD.parent / "walk.toml")])
    assert result.exit_code == 2 and "is a sequence" in result.stderr


def test_plot_writes_a_non_blank_png_of_the_requested_size(tmp_path: Path) -> None:
    out = tmp_path / "tripod.png"
    result = invoke(["plot", str(fast_copy(tmp_path)), "-o", str(out), "--size", "900x600"])
    assert result.exit_code == 0, result.output
    assert "6 joints (12 more; choose with --joints)" in result.stderr
    import matplotlib.image

    image = matplotlib.image.imread(out)
    assert image.shape[:2] == (600, 900)
    assert image[..., :3].std() > 0.05  # not blank
    reds = (image[..., 0] > 0.9) & (image[..., 1] < 0.2) & (image[..., 2] < 0.2)
    assert reds.sum() > 10  # the violations are marked


def test_plot_refuses_an_unknown_joint_and_a_bad_size() -> None:
    result = invoke(["plot", str(TRIPOD), "--joints", "knee"])
    assert result.exit_code == 2 and "'knee' is not a joint" in result.stderr
    result = invoke(["plot", str(TRIPOD), "--size", "big"])
    assert result.exit_code == 2 and "--size must be WIDTHxHEIGHT" in result.stderr


@pytest.mark.realtime
def test_plot_without_matplotlib_says_how_to_install_it(tmp_path: Path) -> None:
    script = textwrap.dedent(
        f"""
        import sys
        sys.modules["matplotlib"] = None  # as if the plot extra were not installed
        from motionkit.cli import main
        sys.argv = ["motionkit", "plot", {str(TRIPOD)!r}, "-o", {str(tmp_path / "x.png")!r}]
        main()
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 2
    assert "pip install 'motionkit[plot]'" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.realtime
def test_check_imports_neither_matplotlib_nor_scipy_nor_the_sdk() -> None:
    script = textwrap.dedent(
        f"""
        import sys
        from motionkit.cli import app
        try:
            app(["check", {str(TRIPOD)!r}], standalone_mode=False)
        except SystemExit:
            pass
        heavy = [m for m in ("matplotlib", "scipy", "dynamixel_sdk", "serial") if m in sys.modules]
        print("heavy:", heavy)
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60, check=False)
    assert "heavy: []" in done.stdout, done.stdout + done.stderr


def test_import_csv_round_trips_an_export(tmp_path: Path) -> None:
    csv_file = tmp_path / "keys.csv"
    result = invoke(["export", str(TRIPOD.parent / "stand-up.toml"), "--rate", "4", "-o", str(csv_file)])
    assert result.exit_code == 0
    out = tmp_path / "from-csv.toml"
    result = invoke(
        [
            "import",
            "csv",
            str(csv_file),
            "--robot",
            str(TRIPOD.parent / "robot.toml"),
            "-o",
            str(out),
            "--method",
            "clamped",
        ],
    )
    assert result.exit_code == 0, result.output
    check = invoke(["check", str(out), "--json"])
    assert check.exit_code == 0 and json.loads(check.stdout)["duration_s"] == pytest.approx(2.5)


def test_import_csv_refuses_an_unknown_column(tmp_path: Path) -> None:
    csv_file = tmp_path / "bad.csv"
    csv_file.write_text("t_s,coxa_lf_deg,knee_deg\n0,0,0\n1,1,1\n", encoding="utf-8")
    out = tmp_path / "x.toml"
    result = invoke(["import", "csv", str(csv_file), "--robot", str(TRIPOD.parent / "robot.toml"), "-o", str(out)])
    assert result.exit_code == 2 and "line 1: column 'knee_deg' is not a joint" in result.stderr
    assert not out.exists()


def test_import_mtn_reports_what_it_wrote(tmp_path: Path) -> None:
    source = ROOT.parent / "shared" / "data" / "mtn" / "bio_prm_humanoidtypea_en.mtn"
    if not source.exists() and not os.environ.get("CI"):
        pytest.skip("shared/data is not beside this checkout")
    robot = ROOT / "profiles" / "bioloid" / "robot.toml"
    result = invoke(["import", "mtn", str(source), "--robot", str(robot), "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "225 motions and 104 sequences written" in result.stdout
    assert "skipped" not in result.stderr
    assert invoke(["check", str(tmp_path / "025-sit-down.toml")]).exit_code == 0
    two_joints = MALFORMED / "robot.toml"  # ids 1 and 2 only
    wrong = invoke(["import", "mtn", str(source), "--robot", str(two_joints), "--out", str(tmp_path / "x")])
    assert wrong.exit_code == 2
    assert "has no joint for servo id(s) [3, 4, 5" in wrong.stderr
