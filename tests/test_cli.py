"""The command line: exit codes and output of every command."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import typer
from typer.models import CommandInfo

import motionkit as mk
from motionkit.cli import app
from tests.clirun import invoke


def test_methods_lists_every_family_with_its_options() -> None:
    result = invoke(["methods"])
    assert result.exit_code == 0
    for name in mk.methods():
        assert name in result.output
    assert "velocities_rad_s (required)" in result.output


def test_demo_tours_the_engine_and_ends_within_limits() -> None:
    result = invoke(["demo", "--rate", "100", "--loops", "2"])
    assert result.exit_code == 0, result.output
    assert "natural                  C2" in result.output
    assert "linear                   C0" in result.output
    assert "exact check passes" in result.output
    assert "at 100 Hz" in result.output


def test_demo_refuses_a_bad_rate_with_exit_code_2() -> None:
    for rate in ("0", "nan", "-5"):
        result = invoke(["demo", "--rate", rate])
        assert result.exit_code == 2, (rate, result.output)
    result = invoke(["demo", "--rate", "fast"])
    assert result.exit_code == 2
    assert "Traceback" not in result.output


def test_bench_engine_reports_every_workload_against_a_reference() -> None:
    result = invoke(["bench", "engine", "--repeat", "1", "--json"])
    # a target can be missed on a loaded machine (exit 1); the report must still be whole
    assert result.exit_code in (0, 1), result.output
    rows = json.loads(result.stdout)
    assert [r["workload"] for r in rows] == [
        "fit + p,v,a at 1 kHz (60,001 x 18)",
        "fit + positions at 1 kHz",
        "one setpoint from stream (p,v,a)",
        "check_limits, 18 joints x 1,000 segments",
    ]
    for row in rows:
        assert row["ours_s"] > 0 and row["reference_s"] > 0
        assert row["ratio"] == row["ours_s"] / row["reference_s"]
    assert (result.exit_code == 1) == any(r["met"] is False for r in rows)


@pytest.mark.realtime
def test_python_dash_m_and_version() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "motionkit", "--version"],
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    assert done.returncode == 0
    assert done.stdout.strip() == f"motionkit {mk.__version__}"


def _every_command(typer_app: typer.Typer, path: tuple[str, ...] = ()) -> list[tuple[tuple[str, ...], CommandInfo]]:
    found = [((*path, info.name or info.callback.__name__), info) for info in typer_app.registered_commands]  # type: ignore[union-attr]
    for group in typer_app.registered_groups:
        found += _every_command(group.typer_instance, (*path, str(group.name)))  # type: ignore[arg-type]
    return found


@pytest.mark.parametrize(("command", "info"), _every_command(app), ids=[" ".join(c) for c, _ in _every_command(app)])
def test_every_commands_help_says_its_words_and_names_its_options(command: tuple[str, ...], info: CommandInfo) -> None:
    """Rich markup ate '[timing]', a parser's metavar was '<function>', and hard-wrapped
    docstrings broke the list of commands mid-sentence."""
    result = invoke([*command, "--help"], env={"COLUMNS": "100"})
    assert result.exit_code == 0, result.output
    assert "<function>" not in result.output
    for paragraph in (info.help or "").split("\n\n"):  # one line a paragraph, but list items
        assert all(line.startswith("- ") for line in paragraph.split("\n")[1:]), paragraph
    assert info.short_help and "\n" not in info.short_help
    if command == ("retime",):
        assert "(a [timing] table)" in " ".join(result.output.split())


def test_a_breach_is_exit_1_in_degrees_in_check_play_and_simulate(tmp_path: Path) -> None:
    pan_tilt = Path(__file__).resolve().parent.parent / "profiles" / "pan-tilt"
    slow = (pan_tilt / "robot.toml").read_text().replace("max_velocity_deg_s = 300.0", "max_velocity_deg_s = 30.0", 1)
    (tmp_path / "robot.toml").write_text(slow)
    (tmp_path / "scan.toml").write_text((pan_tilt / "scan.toml").read_text())
    for command in ("check", "simulate", "play"):
        done = subprocess.run(
            [sys.executable, "-m", "motionkit", command, str(tmp_path / "scan.toml")],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert done.returncode == 1, (command, done.stderr)
        said = done.stdout + done.stderr
        assert "pan: velocity 47.0 deg/s at t=4.0000 s, limit 30.0" in said, said
        assert "rad/s" not in said
