"""The example scripts run as a user runs them, on the built-in emulated chain."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import motionkit as mk

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def run(name: str, *args: str) -> str:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, timeout=120, check=False
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and "Warning" not in done.stderr, done.stderr
    return done.stdout


@pytest.mark.realtime
def test_the_pan_tilt_looks_around_and_changes_its_mind() -> None:
    out = run("01_pan_tilt_look_around.py")
    assert "the slow look: replaced" in out
    assert "the glance: completed" in out and "the double take: completed" in out
    assert "now at pan 0.000 rad, tilt 0.000 rad" in out.replace("-0.000", "0.000")


@pytest.mark.realtime
def test_the_hexapod_stands_walks_and_sits() -> None:
    out = run("02_hexapod_stand_walk_sit.py")
    assert "sat down: completed" in out


@pytest.mark.realtime
def test_the_head_follows_a_moving_target() -> None:
    out = run("03_follow_a_moving_target.py")
    lag = float(out.split("behind the target by ")[1].split(" deg")[0])
    # it followed: behind by less than three quarters of the target's 80 deg sweep (42 deg seen
    # on a loaded machine, where the script's 50 Hz targets come late)
    assert out.startswith("followed for 3 s") and lag < 60.0


@pytest.mark.realtime
def test_the_head_breathes_under_its_scan_then_scans_mirrored() -> None:
    out = run("04_breathing_under_a_scan.py")
    assert "scan with breathing: within limits True, tilt at most 22.0 deg" in out
    assert "breathing scan: completed; mirrored scan: completed" in out


@pytest.mark.realtime
def test_the_bioloid_gp_kicks_right_then_left() -> None:
    out = run("05_mirrored_kick.py")
    assert "within limits True" in out and "right kick: completed; left kick: completed" in out


@pytest.mark.realtime
def test_the_hexapod_walks_then_waves() -> None:
    out = run("06_walk_then_wave.py")
    assert "within limits True" in out and "walked and waved: completed" in out


@pytest.mark.realtime
def test_a_pan_tilt_follows_another_posed_by_hand(tmp_path: Path) -> None:
    out = run("07_puppeteering.py", str(tmp_path / "take.toml"))
    assert "followed: completed" in out and "the follower ended at pan 0.0, tilt 20.0 deg" in out
    assert "recorded take.toml: within limits True" in out
    assert mk.load_motion(tmp_path / "take.toml").joints == ("pan", "tilt")


@pytest.mark.realtime
def test_the_head_looks_at_things_and_follows_a_ball() -> None:
    out = run("08_look_at_things.py")
    offs = [float(v) for v in re.findall(r"([\d.]+) deg off", out)]
    assert "looked at the door: completed" in out and "looked at the desk: completed" in out
    assert len(offs) == 3 and max(offs) < 0.05, out


@pytest.mark.realtime
def test_the_arm_picks_and_places_in_places_then_draws_a_line() -> None:
    out = run("09_pick_and_place_in_places.py")
    assert "pick and place: completed" in out and "a straight line of 128 mm: completed" in out
    within = float(out.split("within ")[1].split(" mm")[0])
    assert within <= 0.5 and "hand at [200.0, -100.0, 200.0] mm" in out


@pytest.mark.realtime
def test_the_humanoid_lifts_a_foot_with_the_other_planted() -> None:
    out = run("10_lift_a_foot.py")
    assert "left foot up 30.0 mm, right foot moved 0.000 mm" in out
    assert "lifted and put down: completed" in out


@pytest.mark.realtime
@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_every_example_is_tested_here(script: str) -> None:
    tested = Path(__file__).read_text(encoding="utf-8")
    assert f'run("{script}"' in tested
