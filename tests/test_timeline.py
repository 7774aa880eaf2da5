"""The timeline: pieces of curve on the loop's clock, edited by replacing them."""

from __future__ import annotations

import dataclasses

import numpy as np

import motionkit as mk
from motionkit.moves import JointState, MoveGenerator
from motionkit.timeline import Piece, Timeline
from tests.paths import PAN_TILT, PROFILES


def scan_after_a_gap() -> tuple[Timeline, MoveGenerator, float]:
    """The pan-tilt scan played from rest, then a gap at 1.0 s (the servos taken at rest there,
    the timeline rejoined at 1.05 s): the move back onto the scan is in charge, and the scan,
    shifted later, started before it. Returns the timeline, its generator and the move's middle."""
    generator = MoveGenerator(mk.load_robot(PAN_TILT).limits())
    timeline = Timeline(generator, JointState.at_rest(np.zeros(2)))
    scan = mk.load_motion(PROFILES / "pan-tilt" / "scan.toml").curve()
    timeline.command(0.0, timeline.into_motion(JointState.at_rest(np.zeros(2)), scan, None, 0.0, owner=1))
    held = JointState.at_rest(timeline.state(1.0)[0])
    timeline.rejoin(1.05, 1.0, held)
    catch = timeline.piece(1.05)
    assert not catch.motion and catch.t0_s == 1.05  # the move back onto the scan
    assert timeline.pieces[timeline.pieces.index(catch) + 1].t0_s < 1.05  # the scan began before it
    return timeline, generator, 0.5 * (catch.t0_s + catch.end_s)


def test_a_command_during_the_move_back_after_a_gap_takes_over_from_then() -> None:
    """A stop asked for while the move back onto a motion runs: from then on the goals follow
    the stop. Kept pieces were once chosen by their starts, so the move back went on past the
    stop's start and the goals then jumped into the stop's middle (547 deg/s on a loaded
    machine, caught by the runtime guard)."""
    timeline, generator, t2 = scan_after_a_gap()
    state = JointState.from_array(timeline.state(t2))
    ramp = generator.stop(state)
    assert ramp is not None
    stop = Piece(ramp, t2, t2 + ramp.duration_s, owner=2)
    timeline.command(t2, [stop])
    times = np.linspace(t2, t2 + ramp.duration_s, 50)
    followed = np.array([timeline.state(t) for t in times])
    expected = np.array([stop.state(t) for t in times])
    np.testing.assert_allclose(followed, expected, atol=1e-12)
    assert timeline.owner_at(t2 + 1e-3) == 2


def test_before_keeps_what_ran_and_ends_the_piece_in_charge_at_the_time() -> None:
    timeline, _, t2 = scan_after_a_gap()
    kept = timeline.before(t2)
    assert kept[-1].end_s == t2 and not kept[-1].motion  # the move back, ended there
    assert all(p.end_s <= t2 for p in kept)
    assert not any(p.motion and p.end_s > t2 for p in kept)  # the shifted scan is not kept


def test_a_gap_near_the_end_of_a_timed_move_keeps_the_queue_behind_its_catch() -> None:
    """A gap 20 ms before a timed move's end, and a timed move queued behind it: the move back
    onto the first takes longer than what was left of it, and once aimed past its end (its end
    state, but the timing of a point beyond), so the queue was shifted to start before the move
    back had ended, and the goals jumped into the middle of the queued move (-11,173 deg/s^2,
    caught by the runtime guard on a loaded machine). The queue now starts where the move back
    ends, and the commanded state is continuous throughout."""
    from motionkit.eases import eased

    limits = mk.load_robot(PAN_TILT).limits()
    generator = MoveGenerator(limits)
    timeline = Timeline(generator, JointState.at_rest(np.radians([80.0, 10.0])))
    start = JointState.at_rest(np.radians([80.0, 10.0])).as_array()
    up, _ = eased(start, np.radians([80.0, 20.0]), limits, 0.1)
    down, _ = eased(JointState.at_rest(np.radians([80.0, 20.0])).as_array(), np.radians([80.0, 0.0]), limits, 0.1)
    first = Piece(up, 0.0, up.duration_s, owner=4, timed=True)
    queued = Piece(down, up.duration_s, up.duration_s + down.duration_s, owner=5, timed=True)
    timeline.command(0.0, [first, queued])
    left = up.duration_s - 0.02  # the last goal, 20 ms before the end; the gap ends 30 ms later
    held = JointState.at_rest(timeline.state(left)[0])
    timeline.rejoin(left + 0.03, left, held)
    catch = timeline.piece(left + 0.03)
    after = next(p for p in timeline.pieces if p.owner == 5)
    assert after.t0_s >= catch.end_s - 1e-12, (after.t0_s, catch.end_s)  # not before the move back ends
    t = np.arange(left + 0.03, after.end_s, 1e-4)
    p = np.array([timeline.state(x)[0] for x in t])
    speed = np.abs(np.diff(p, axis=0)).max(axis=0) / 1e-4
    assert np.all(speed <= limits.max_velocity_rad_s * 1.001), np.degrees(speed)  # no jump anywhere


def test_a_gap_before_a_switch_behind_a_move_back_takes_up_what_took_over() -> None:
    """Pieces as repeated gaps and a plan leave them: a move back after one gap (move 1's, in
    charge), the rest of move 1 (shifted, begun before it), cut short where a target took over
    at 0.54 s, then the target's move. A gap at 0.52 s, before that switch, came back onto move 1
    (told already that it was replaced) rather than the target's move: the piece in charge at
    the last goal was not the one cut short."""
    from motionkit.timeline import hold

    generator = MoveGenerator(mk.load_robot(PAN_TILT).limits())
    timeline = Timeline(generator)
    here = JointState.at_rest(np.zeros(2))
    target = generator.move(here, JointState.at_rest(np.array([0.3, -0.2])))
    assert target is not None
    back = dataclasses.replace(hold(np.zeros(2), 0.50, owner=1), end_s=0.527)
    rest = dataclasses.replace(hold(np.zeros(2), 0.46, owner=1), end_s=0.54, cut=True, timed=True)
    timeline.replace([back, rest, Piece(target, 0.54, 0.54 + target.duration_s, owner=-1)])
    timeline.rejoin(0.73, 0.52, here)
    assert timeline.owners_after(0.73) == [-1]
    end = timeline.pieces[-1]
    np.testing.assert_allclose(end.state(end.end_s)[0], [0.3, -0.2], atol=1e-12)
