"""Random scripts on a fake clock (DESIGN.md, invariants 2, 7, 11): sequences of every public
command of the live robot, with random arguments within the limits and on them, random waits
between them, bursts planned as one batch, and random host stalls, driven through the live
robot's planner and the player's loop on the servo model without real time (tests/scripted.py).
Every goal sent is judged: inside the position limits, consecutive goals within the velocity and
acceleration limits by their planned times; no internal error (only refusals, which are
LimitErrors said in the move's ending), and no fault.

Each example is a whole script, so thousands run in CI without real time; a seed that failed
once is kept below as an ``@example``."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import motionkit as mk
from motionkit.messages import Target
from tests.paths import HEXAPOD, PAN_TILT, PROFILES
from tests.scripted import Stall, keeps_limits, run_script
from tests.strategies import live_commands

RATE_HZ = 100.0
ROBOTS = {"pan-tilt": (PAN_TILT, "pan-tilt/scan.toml"), "hexapod": (HEXAPOD, "hexapod/tripod.toml")}
_LOADED = {name: (mk.load_robot(path), mk.load_motion(mk.shipped(motion))) for name, (path, motion) in ROBOTS.items()}


@st.composite
def scripts(draw: st.DrawFn) -> tuple[str, dict[float, object]]:
    """A robot and a script: 3-12 steps, each a command, a burst of 2-3 planned as one, or a
    stall of the host (15-300 ms), at random times a few cycles to a second apart."""
    robot = draw(st.sampled_from(sorted(ROBOTS)))
    ids: list[int] = []
    script: dict[float, object] = {}
    t = 0.0
    for _ in range(draw(st.integers(3, 12))):
        t += draw(st.sampled_from([0.0, 0.02, 0.05, 0.13, 0.3, 0.7, 1.2]))
        t = round(t + 0.001, 3)
        step = draw(st.integers(0, 9))
        if step == 0:
            script[t] = Stall(draw(st.sampled_from([0.015, 0.06, 0.2, 0.3])))
        elif step == 1:
            script[t] = [draw(live_commands(*_LOADED[robot], ids)) for _ in range(draw(st.integers(2, 3)))]
        else:
            script[t] = draw(live_commands(*_LOADED[robot], ids))
    return robot, script


def judged(robot: str, script: dict[float, object]) -> None:
    path = ROBOTS[robot][0]
    end = max(script) + 1.5
    run = run_script(path, script, end, RATE_HZ, tracking=False)  # the goals are judged, not the model's lag
    limits = run.limits
    assert run.outcome != "fault", run.message
    assert np.all(run.goals_rad >= limits.min_rad - 1e-9) and np.all(run.goals_rad <= limits.max_rad + 1e-9)
    assert keeps_limits(run, RATE_HZ), run.endings
    for ending in run.endings:  # a refusal is said in words, never an internal error
        assert "internal error" not in ending.message, ending.message


# 40 scripts a run (CI's profile is derandomised: the same 40 each time); more with
# MOTIONKIT_SCRIPT_EXAMPLES=2000, as the campaign behind the issue ran
@settings(max_examples=int(os.environ.get("MOTIONKIT_SCRIPT_EXAMPLES", "40")))
@given(scripts())
def test_random_scripts_keep_every_goal_within_the_limits(case: tuple[str, dict[float, object]]) -> None:
    judged(*case)


def streams_through_stalls(robot_file: Path, script: dict[float, object], rng: np.random.Generator) -> None:
    """A 101 s stream of targets with 100 stalls of the host added to it, 20-300 ms each, one a
    second at a random moment: no fault, every goal within the limits, and the stalls were
    real (the loop saw gaps in its goals). (Stalls closer together are the overload the player
    rightly faults on.)"""
    for second in range(100):
        at = round(second + 0.5 + float(rng.uniform(0.0, 0.6)), 4) + 0.0001
        script[at] = Stall(float(rng.uniform(0.02, 0.3)))
    run = run_script(robot_file, script, 102.0, RATE_HZ, tracking=False)
    assert run.outcome != "fault", run.message
    assert keeps_limits(run, RATE_HZ)
    assert (np.diff(run.t_s) > 0.0201).sum() >= 50


def test_a_tracker_streams_through_a_hundred_stalls_without_a_fault() -> None:
    """A tracker's set_target at 60 Hz after a point moving at half the velocity limit, through
    100 stalls of the host of 20-300 ms, one a second at a random moment: no fault (a rejoin once
    aimed at a cut state on a limit, which Ruckig refused), and every goal within the limits.
    (Stalls closer together are the overload the player rightly faults on.)"""
    limits = _LOADED["pan-tilt"][0].limits()
    rng = np.random.default_rng(33)
    amplitude = 1.3 * limits.max_rad  # past the range part of the time: held at its edge, as a puppet's leader is
    omega = 0.5 * limits.max_velocity_rad_s / amplitude  # peak speed: half the limit
    script: dict[float, object] = {}
    for k in range(1, 6061):  # 101 s at 60 Hz
        t = round(k / 60.0, 4)
        point = amplitude * np.sin(omega * t + np.array([0.0, 1.0]))
        script[t] = Target(np.clip(point, limits.min_rad, limits.max_rad))
    streams_through_stalls(PAN_TILT, script, rng)


@pytest.mark.parametrize("follower", [PAN_TILT, PROFILES / "arm" / "robot.toml"], ids=["pan-tilt", "arm"])
def test_a_puppet_session_streams_through_a_hundred_stalls_without_a_fault(follower: Path) -> None:
    """A puppet session as ``puppeteer`` drives its follower: the leader read at 50 Hz and each
    reading, held inside the follower's range, its target. The hand moves the leader as hands
    do: smooth strokes, sudden grabs to a new pose, rests, past the follower's range at times;
    100 stalls of the follower's host of 20-300 ms, one a second: no fault, every goal within
    the limits."""
    limits = mk.load_robot(follower).limits()
    rng = np.random.default_rng(34)
    span = limits.max_rad - limits.min_rad
    pose = np.zeros(limits.joints)
    aim = np.zeros(limits.joints)
    script: dict[float, object] = {}
    for k in range(1, 5051):  # 101 s at 50 Hz
        if rng.uniform() < 0.02:  # a new stroke: somewhere else, at times past the range
            aim = rng.uniform(limits.min_rad - 0.2 * span, limits.max_rad + 0.2 * span)
        if rng.uniform() < 0.003:  # a grab: the leader is there at once
            pose = np.array(aim)
        pose = pose + np.clip(aim - pose, -0.06, 0.06)  # a hand's stroke: up to 3 rad/s
        script[round(k / 50.0, 4)] = Target(np.clip(pose, limits.min_rad, limits.max_rad))
    streams_through_stalls(follower, script, rng)
