"""Pause, resume and seek on a live robot's loop (planned as the live robot plans them), judged
by the goals it sent: never a jump, always within the limits, the motion's own timing kept."""

from __future__ import annotations

import math

import numpy as np
import pytest

import motionkit as mk
from motionkit.messages import Goto, Outcome, Pause, Play, Resume, Seek
from tests.paths import PAN_TILT, ROOT
from tests.scripted import Run, keeps_limits, run_script

SCAN = ROOT / "profiles" / "pan-tilt" / "scan.toml"


def scan(loops: int | None = None) -> Play:
    return Play(1, mk.load_motion(SCAN).named(), loops, False)


def progress_at(run: Run, t_s: float) -> float:
    """Time into the motion at the first cycle at or after loop time ``t_s``."""
    return next(p for t, p in run.progress if t >= t_s)


def ended(run: Run, move_id: int) -> list[tuple[Outcome, str]]:
    return [(e.outcome, e.message) for e in run.endings if e.move_id == move_id]


def test_a_paused_motion_rests_where_it_was_and_resumes_there_with_its_own_timing() -> None:
    run = run_script(PAN_TILT, {0.0: scan(), 2.0: Pause(2), 3.5: Resume(3)}, until_s=6.0)
    assert keeps_limits(run)
    t, q = run.t_s, run.goals_rad
    still = q[(t > 2.6) & (t < 3.5)]
    assert np.ptp(still, axis=0).max() == 0.0  # at rest while paused
    paused_at = progress_at(run, 2.0)
    # back on the motion: from where the move onto it ends, the motion's own time again
    motion = mk.load_motion(SCAN).curve()
    into = dict(run.progress)
    late = [k for k, tk in enumerate(t) if 4.5 < tk < 5.9 and tk in into]
    expected = motion(np.mod([into[t[k]] for k in late], motion.duration_s) + motion.start_s)
    assert len(late) > 100 and np.allclose(q[late], expected, atol=math.radians(0.01))
    moved_on = progress_at(run, 5.0) - paused_at
    assert 0.5 < moved_on < 5.0 - 3.5  # it went on from where it paused, less the move back
    assert ended(run, 1) == []  # the play itself never ended
    assert ended(run, 2) == [] and ended(run, 3) == []  # each of those ends with its move (the loop's report)


def test_seek_takes_the_motion_there_with_a_move_and_it_plays_on() -> None:
    run = run_script(PAN_TILT, {0.0: scan(), 2.0: Seek(2, 0.25)}, until_s=4.0)
    assert keeps_limits(run)
    before, after = progress_at(run, 1.99), progress_at(run, 3.5)
    assert before > 1.0 and 0.25 < after < 0.25 + 1.5  # back near the start, then on
    v = np.diff(run.goals_rad, axis=0) / np.diff(run.t_s)[:, None]
    assert np.abs(v).max() <= run.limits.max_velocity_rad_s.max() * (1 + 1e-6) + 0.2  # a move, not a jump


def test_seek_while_paused_goes_to_that_pose_at_rest_and_resume_plays_from_there() -> None:
    motion = mk.load_motion(SCAN).curve()
    run = run_script(PAN_TILT, {0.0: scan(), 1.5: Pause(2), 2.5: Seek(3, 1.0), 4.0: Resume(4)}, until_s=6.0)
    assert keeps_limits(run)
    t, q = run.t_s, run.goals_rad
    there = q[(t > 3.5) & (t < 4.0)]
    assert np.allclose(there, motion(motion.start_s + 1.0)[0], atol=math.radians(1e-3))  # the pose at 1 s, at rest
    assert 1.0 < progress_at(run, 5.5) < 1.0 + 1.5


def test_pause_resume_and_seek_are_refused_where_there_is_nothing_to_do() -> None:
    run = run_script(
        PAN_TILT,
        {0.0: Pause(1), 0.1: Resume(2), 0.2: Seek(3, 1.0), 0.3: scan(loops=1), 0.5: Seek(4, 99.0)},
        until_s=1.0,
    )
    assert ended(run, 1) == [(Outcome.REFUSED, "nothing is playing to pause")]
    assert ended(run, 2) == [(Outcome.REFUSED, "nothing is paused to resume")]
    assert ended(run, 3) == [(Outcome.REFUSED, "nothing is playing (or paused) to seek in")]
    ((outcome, message),) = ended(run, 4)
    assert outcome == Outcome.REFUSED and message.startswith("seek to 99 s: the motion plays")


def test_a_goto_while_paused_replaces_the_paused_motion() -> None:
    goto = Goto(3, np.radians([10.0, 5.0]), None, "minjerk", False)
    run = run_script(PAN_TILT, {0.0: scan(), 1.5: Pause(2), 2.5: goto}, until_s=4.0)
    assert ended(run, 1) == [(Outcome.REPLACED, "a newer move took over (it was paused)")]
    assert np.allclose(run.goals_rad[-1], np.radians([10.0, 5.0]), atol=math.radians(1e-3))
    assert keeps_limits(run)


@pytest.mark.parametrize("at", [0.05, 0.9, 1.7])
def test_a_pause_anywhere_in_the_scan_comes_to_rest_within_the_limits(at: float) -> None:
    run = run_script(PAN_TILT, {0.0: scan(), 0.4 + at: Pause(2)}, until_s=3.0)
    assert keeps_limits(run)
    v = np.diff(run.goals_rad, axis=0) / np.diff(run.t_s)[:, None]
    assert np.abs(v[-20:]).max() == 0.0


def test_a_play_with_a_start_time_reaches_its_first_pose_ahead_and_begins_then() -> None:
    """``start_at``: a rest-to-rest motion's first pose reached ahead and held, the motion begun
    at 2.0 s to the cycle (the loop's clock starts at 0 here); the scan, which starts moving,
    reached in its first state exactly then; one that cannot get there in time is refused."""
    from motionkit.eases import eased

    limits = mk.load_robot(PAN_TILT).limits()
    first = np.radians([20.0, 10.0])
    start = np.zeros((3, 2))
    start[0] = first
    nod, _ = eased(start, np.radians([-20.0, 0.0]), limits, 1.0, "minjerk")
    timed = Play(1, mk.JointCurve(nod, ("pan", "tilt")), 1, False, start_mono_s=2.0)
    scanning = Play(2, mk.load_motion(SCAN).named(), 1, False, start_mono_s=5.0)
    soon = Play(3, mk.load_motion(SCAN).named(), 1, False, start_mono_s=6.52)
    run = run_script(PAN_TILT, {0.0: timed, 3.5: scanning, 6.5: soon}, until_s=7.0)
    assert keeps_limits(run)
    t, q = run.t_s, run.goals_rad
    assert np.allclose(q[(t > 1.2) & (t <= 2.0)], first, atol=math.radians(1e-3))  # there ahead, still
    assert progress_at(run, 2.0) == 0.0 and progress_at(run, 2.5) == pytest.approx(0.5, abs=0.011)
    assert progress_at(run, 4.99) == 0.0 and progress_at(run, 5.5) == pytest.approx(0.5, abs=0.011)
    scan_start = mk.load_motion(SCAN).curve()
    at_start = q[np.argmin(np.abs(t - 5.0))]
    assert np.allclose(at_start, scan_start(scan_start.start_s)[0], atol=math.radians(0.05))
    ((outcome, message),) = ended(run, 3)
    assert outcome == Outcome.REFUSED and "reaching the motion's first pose takes" in message
