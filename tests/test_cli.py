"""The command line: exit codes and output of every command."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from typer.testing import CliRunner

import motionkit as mk
from motionkit.cli import app

runner = CliRunner()


def test_methods_lists_every_family_with_its_options() -> None:
    result = runner.invoke(app, ["methods"])
    assert result.exit_code == 0
    for name in mk.methods():
        assert name in result.output
    assert "velocities_rad_s (required)" in result.output


def test_demo_tours_the_engine_and_ends_within_limits() -> None:
    result = runner.invoke(app, ["demo", "--rate", "100", "--loops", "2"])
    assert result.exit_code == 0, result.output
    assert "natural                  C2" in result.output
    assert "linear                   C0" in result.output
    assert "exact check passes" in result.output
    assert "at 100 Hz" in result.output


def test_demo_refuses_a_bad_rate_with_exit_code_2() -> None:
    for rate in ("0", "nan", "-5"):
        result = runner.invoke(app, ["demo", "--rate", rate])
        assert result.exit_code == 2, (rate, result.output)
    result = runner.invoke(app, ["demo", "--rate", "fast"])
    assert result.exit_code == 2
    assert "Traceback" not in result.output


def test_bench_engine_reports_every_workload_against_a_reference() -> None:
    result = runner.invoke(app, ["bench", "engine", "--repeat", "1", "--json"])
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
