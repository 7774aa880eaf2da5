"""The live robot's loop process as a state machine (DESIGN.md, invariants 2, 7, 11): hypothesis
drives its own loop and planner (tests/stepped.py, on the servo model and a fake clock) with
random sequences of every public command (random arguments inside the limits and on them),
waits of random lengths, host stalls and late bus writes, and after every step judges what was
sent: every goal inside the position limits, consecutive goals within the velocity and
acceleration limits by their planned times (across a gap: from rest at the last goal), no
internal error and no fault but the designed overload one. Once the robot is closed, every move
asked ended exactly once, and every completed timed move took its duration (or what its note
says it was stretched to), plus no more than what its note says the gaps held it up by.

No real time: CI runs 1,000 sequences of up to 25 steps, a run elsewhere a hundred
(MOTIONKIT_MACHINE_EXAMPLES sets how many); a sequence that failed once is kept in the database
and replayed first, and the ones that found a defect are kept below as tests of their own."""

from __future__ import annotations

import math
import os
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule

import motionkit as mk
from motionkit import compose
from motionkit.messages import (
    Cancel,
    Fault,
    Goto,
    LayerChange,
    LayerStart,
    Outcome,
    Pause,
    Play,
    Resume,
    Seek,
    Stop,
    Target,
)
from tests.paths import HEXAPOD, PAN_TILT, PROFILES
from tests.scripted import keeps_limits
from tests.stepped import SteppedRobot
from tests.strategies import live_commands

RATE_HZ = 100.0
ROBOTS = {
    "pan-tilt": (PAN_TILT, "pan-tilt/scan.toml"),
    "arm": (PROFILES / "arm" / "robot.toml", "arm/pick-and-place.toml"),
    "hexapod": (HEXAPOD, "hexapod/tripod.toml"),
}
_LOADED = {name: (mk.load_robot(path), mk.load_motion(mk.shipped(motion))) for name, (path, motion) in ROBOTS.items()}
_LATER = re.compile(r"([0-9.]+) s later than planned")
_STRETCHED = re.compile(r"stretched from [0-9.]+ s to ([0-9.]+) s")


def _own_id(command: object) -> int | None:
    """The id of the report a command is answered with (None: it has none)."""
    if isinstance(command, Goto | Play | Pause | Resume | Seek | Stop):
        return command.move_id
    if isinstance(command, LayerStart):
        return command.layer_id
    if isinstance(command, LayerChange):
        return command.change_id
    return None


class LiveRobotMachine(RuleBasedStateMachine):
    """One live robot from rest, its script's commands, and the host's stalls."""

    def __init__(self) -> None:
        super().__init__()
        self.robot: SteppedRobot | None = None
        self.ids: list[int] = []
        self.asked: dict[int, object] = {}
        self.judged = 0  # goals judged so far

    @initialize(name=st.sampled_from(sorted(ROBOTS)))
    def start(self, name: str) -> None:
        self.name = name
        self.robot = SteppedRobot(ROBOTS[name][0], RATE_HZ)

    @property
    def live(self) -> SteppedRobot:
        assert self.robot is not None
        return self.robot

    # ------------------------------------------------------------------ the script
    @rule(data=st.data())
    def command(self, data: st.DataObject) -> None:
        sent = data.draw(live_commands(*_LOADED[self.name], self.ids))
        self._send(sent)

    @rule(data=st.data(), size=st.integers(2, 3))
    def burst(self, data: st.DataObject, size: int) -> None:
        """Commands in one go (planned as one batch, as a script's calls in a row are)."""
        for _ in range(size):
            self._send(data.draw(live_commands(*_LOADED[self.name], self.ids)))

    @rule()
    def stop(self) -> None:
        self.ids.append(len(self.ids) + 1)
        self._send(Stop(self.ids[-1]))

    @rule(cycles=st.sampled_from([1, 2, 5, 13, 30, 70, 120]))
    def wait(self, cycles: int) -> None:
        self.live.cycles(cycles)

    @rule(seconds=st.sampled_from([0.015, 0.06, 0.2, 0.3]))
    def stall(self, seconds: float) -> None:
        """The host stalls in the next cycle (its goal goes out late), then the loop goes on."""
        self.live.stall_s = seconds
        self.live.cycles(3)

    @rule(seconds=st.sampled_from([0.012, 0.05, 0.2]))
    def late_bus(self, seconds: float) -> None:
        """The next write to the bus returns late (the line, not the host)."""
        self.live.late_s = seconds
        self.live.cycles(3)

    def _send(self, command: object) -> None:
        own = _own_id(command)
        if own is not None:
            self.asked[own] = command
        self.live.send(command)  # type: ignore[arg-type]

    # ------------------------------------------------------------------ judged after every step
    @invariant()
    def nothing_broke(self) -> None:
        if self.robot is None:
            return
        assert self.live.error is None, repr(self.live.error)
        for reply in self.live.line.replies:
            if isinstance(reply, Fault):
                assert "cannot keep" in str(reply.error), str(reply.error)  # the designed overload fault only
        for _, report in self.live.reports():
            assert "internal error" not in report.message, report.message

    @invariant()
    def every_goal_within_the_limits(self) -> None:
        if self.robot is None or len(self.live.goals) <= self.judged:
            return
        limits = self.live.limits
        first = max(0, self.judged - 2)  # the new goals and the two before them
        t = np.array([g[0] for g in self.live.goals[first:]])
        q = np.array([g[1] for g in self.live.goals[first:]])
        assert np.all(q >= limits.min_rad - 1e-9) and np.all(q <= limits.max_rad + 1e-9)
        assert keeps_limits(limits, RATE_HZ, t, q), (self.judged, len(self.live.goals))
        self.judged = len(self.live.goals)

    def teardown(self) -> None:
        if self.robot is None:
            return
        self.live.close()
        self.nothing_broke()
        self.every_goal_within_the_limits()
        reports = self.live.reports()
        said = [move_id for move_id, _ in reports]
        assert sorted(said) == sorted(set(said)), said  # none twice
        faulted = any(isinstance(reply, Fault) for reply in self.live.line.replies)
        if not faulted:  # (after a fault the script's next call raises it: what was pending is not said)
            assert set(self.asked) <= set(said), sorted(set(self.asked) - set(said))  # none lost
        for move_id, report in reports:
            command = self.asked.get(move_id)
            if isinstance(command, Goto) and command.duration_s is not None and report.outcome == Outcome.COMPLETED:
                later = sum(float(x) for x in _LATER.findall(report.note))
                stretched = _STRETCHED.search(report.note)
                planned = float(stretched.group(1)) if stretched else command.duration_s
                # the duration is from when it began to move: a gap before that makes it later, not longer
                assert report.duration_s >= planned - 1.5 / RATE_HZ, (command, report)
                if "instead" not in report.note:  # (a time-optimal move may need longer than asked)
                    assert report.duration_s <= planned + later + 1.5 / RATE_HZ, (command, report)


LiveRobotMachine.TestCase.settings = settings(
    # CI runs 1,000 sequences (about 4 minutes here), a run elsewhere 100 unless asked
    max_examples=int(os.environ.get("MOTIONKIT_MACHINE_EXAMPLES", "1000" if os.environ.get("CI") else "100")),
    stateful_step_count=25,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
test_the_live_robot_as_a_state_machine = LiveRobotMachine.TestCase


# ---------------------------------------------------------------------- what the machine found
def _scan() -> mk.JointCurve:
    return _LOADED["pan-tilt"][1].named()


def test_a_play_replaced_in_its_own_batch_is_reported_once() -> None:
    """A play planned and replaced by a later command of the same batch (a cancel of another
    move between them, so it was planned) ended replaced, and was also taken as started: at
    close it was reported a second time, cancelled."""
    robot = SteppedRobot(PAN_TILT, RATE_HZ)
    robot.cycles(3)
    for command in (Play(1, _scan(), 2, False), Cancel(7), Goto(2, np.radians([10.0, np.nan]), None, "minjerk", False)):
        robot.send(command)
    robot.cycles(100)
    robot.close()
    said = robot.reports()
    assert [move_id for move_id, _ in said].count(1) == 1, said
    assert dict(said)[1].outcome == Outcome.REPLACED and dict(said)[2].outcome == Outcome.COMPLETED


def test_commands_not_yet_planned_when_the_robot_closes_are_reported_cancelled() -> None:
    """Commands still waiting to be planned when the script closes the robot each end (a script
    waiting on one hears why) rather than never."""
    robot = SteppedRobot(PAN_TILT, RATE_HZ)
    robot.cycles(3)
    robot.send(Goto(1, np.radians([40.0, 5.0]), 1.0, "minjerk", False))
    robot.send(Play(2, _scan(), 1, True))
    robot.close()
    said = dict(robot.reports())
    assert set(said) == {1, 2}, said
    assert all(r.outcome == Outcome.CANCELLED and "closed" in r.message for r in said.values()), said


@pytest.mark.parametrize("stops", [1, 2])
def test_a_layer_stopped_by_a_stop_is_reported_once(stops: int) -> None:
    """A stop ended a running layer twice: as a move the stop cancelled, and again as a layer
    the stop to rest ended (and two stops in one cycle, the second of which cancelled the first
    before the layer's ending had been said, did the same)."""
    robot = SteppedRobot(PAN_TILT, RATE_HZ)
    wave = compose.oscillator(["tilt"], math.radians(3.0), period_s=1.5)
    robot.send(LayerStart(1, wave, 1.0, 0.3))
    robot.cycles(50)
    for k in range(stops):
        robot.send(Stop(2 + k))
    robot.cycles(50)
    robot.close()
    said = robot.reports()
    assert [move_id for move_id, _ in said].count(1) == 1, said
    assert dict(said)[1].outcome == Outcome.CANCELLED and dict(said)[1 + stops].outcome == Outcome.COMPLETED


@pytest.mark.parametrize("stall_s", [0.2, 0.025])
def test_a_move_replaced_before_a_gap_is_not_taken_up_again_after_it(stall_s: float) -> None:
    """A seek's move replaced by a target whose switch time a gap came before: the move back
    after the gap belonged to the replaced move (its report said so already), which a later
    command then replaced a second time; it is the target's now. (With a gap that ends before
    the switch time, the piece cut there went on until it, a jump the runtime guard caught.)"""
    robot = SteppedRobot(PAN_TILT, RATE_HZ)
    robot.send(Play(1, _scan(), None, False))
    robot.cycles(40)
    robot.send(Seek(2, 1.1))
    robot.cycles(5)  # the seek's move under way
    robot.send(Target(np.radians([-30.0, 10.0])))
    robot.cycles(1)  # the target is planned and taken: its switch is a few cycles ahead
    robot.stall_s = stall_s
    robot.cycles(2)  # the gap; the move back after it under way
    robot.send(Goto(3, np.radians([20.0, 0.0]), None, "minjerk", False))
    robot.cycles(150)
    robot.close()
    said = robot.reports()
    assert sorted(move_id for move_id, _ in said) == [1, 2, 3], said
    assert not any(isinstance(reply, Fault) for reply in robot.line.replies)
    assert keeps_limits(
        robot.limits, RATE_HZ, np.array([g[0] for g in robot.goals]), np.array([g[1] for g in robot.goals])
    )


def test_a_fault_after_a_gap_ends_the_layers_too() -> None:
    """Where no move back onto the timeline keeps the limits after a gap, playback ends in a
    fault holding the last goal; the layers had been faded in again and went on moving the
    robot (and close() waited for them)."""
    robot = SteppedRobot(PAN_TILT, RATE_HZ)
    wave = compose.oscillator(["tilt"], math.radians(5.0), period_s=1.5)
    robot.send(LayerStart(1, wave, 1.0, 0.3))
    robot.send(Goto(2, np.radians([60.0, np.nan]), 3.0, "minjerk", False))
    robot.cycles(100)

    def refused(*_: object) -> tuple[int, float]:
        raise mk.LimitError("no move back onto the motion keeps the position limits")

    robot.server.timeline.rejoin = refused  # type: ignore[method-assign]  # as a rare geometry would
    robot.stall_s = 0.1
    robot.cycles(100)
    faults = [reply for reply in robot.line.replies if isinstance(reply, Fault)]
    assert faults and "after a gap in the goals" in str(faults[0].error)
    t = np.array([g[0] for g in robot.goals])
    gap = int(np.flatnonzero(np.diff(t) > 0.05)[0])
    held = np.array([g[1] for g in robot.goals[gap:]])  # the last goal before the gap, and all after
    assert len(held) >= 2 and np.ptp(held, axis=0).max() == 0.0  # standing at the last goal, layers and all
    said = dict(robot.reports())
    assert said[1].outcome == Outcome.CANCELLED, said
    robot.close()


def test_the_move_back_after_a_gap_is_nobodys_once_the_last_move_arrived() -> None:
    """A gap while only a layer moved the robot (the last move had arrived and been told so):
    the move back onto the timeline's hold was the arrived move's again, and a later command
    replaced it a second time."""
    robot = SteppedRobot(PAN_TILT, RATE_HZ)
    robot.send(Goto(1, np.radians([20.0, 0.0]), None, "minjerk", False))
    robot.cycles(100)
    robot.send(LayerStart(2, compose.oscillator(["tilt"], math.radians(5.0), period_s=1.5), 1.0, 0.3))
    robot.cycles(80)
    robot.stall_s = 0.2
    robot.cycles(2)
    robot.send(Goto(3, np.radians([-20.0, np.nan]), None, "minjerk", False))
    robot.cycles(100)
    robot.close()
    said = robot.reports()
    assert sorted(move_id for move_id, _ in said) == [1, 2, 3], said
    assert dict(said)[1].outcome == Outcome.COMPLETED


def test_a_gap_before_two_switches_takes_up_neither_replaced_move() -> None:
    """Two plans taken a cycle apart, each replacing the one before at a switch time ahead, then
    a gap before either switch: the robot came back onto the first of them (replaced, and told
    so), which a later command replaced a second time."""
    robot = SteppedRobot(PAN_TILT, RATE_HZ)
    robot.send(Goto(1, np.radians([60.0, 20.0]), None, "minjerk", False))
    robot.cycles(20)
    robot.send(Goto(2, np.radians([-60.0, 0.0]), None, "minjerk", False))
    robot.cycles(1)
    robot.send(Target(np.radians([10.0, -10.0])))
    robot.stall_s = 0.021  # the next cycle finds a gap, before the switch of either plan
    robot.cycles(3)
    robot.send(Goto(3, np.radians([20.0, 0.0]), None, "minjerk", False))
    robot.cycles(150)
    robot.close()
    said = robot.reports()
    assert sorted(move_id for move_id, _ in said) == [1, 2, 3], said


@pytest.mark.parametrize("batch", ["seek, cancel", "pause, resume", "pause, seek, resume"])
def test_a_play_edited_twice_in_one_plan_keeps_the_limits_and_ends_each_edit(batch: str) -> None:
    """The issue's campaign: a seek and a cancel in one plan sent goals beyond the acceleration
    limit (the runtime guard ended playback); a pause and a resume in one plan left the pause's
    move never ending. Each edit now ends (reported once), and every goal keeps the limits."""
    robot = SteppedRobot(PAN_TILT, RATE_HZ)
    robot.send(Play(1, _scan(), None, False))
    robot.cycles(120)
    made = {"seek": lambda k: Seek(k, 1.1), "cancel": lambda k: Cancel(1), "pause": Pause, "resume": Resume}
    asked = [made[word](2 + k) for k, word in enumerate(batch.split(", "))]
    for command in asked:
        robot.send(command)
    robot.cycles(300)
    robot.close()
    said = robot.reports()
    ids = [move_id for move_id, _ in said]
    assert sorted(ids) == sorted(set(ids)) and {_own_id(c) for c in asked} - {None} <= set(ids), said
    assert not any(isinstance(reply, Fault) for reply in robot.line.replies)
    t, q = np.array([g[0] for g in robot.goals]), np.array([g[1] for g in robot.goals])
    assert keeps_limits(robot.limits, RATE_HZ, t, q)


def test_a_gap_while_a_layer_holds_a_joint_past_the_room_it_leaves_the_moves() -> None:
    """The arm holds still, a 6 deg wave on its gripper: the moves have the range less the
    wave's reach. A gap near the wave's trough leaves the gripper where the moves may not go,
    and the move back was refused: playback ended in a fault. Now the move back has the whole
    range, the layer waits at 0 until it is done and then fades in again; nothing faults, every
    goal keeps the limits, and the layer goes on."""
    arm = PROFILES / "arm" / "robot.toml"
    robot = SteppedRobot(arm, RATE_HZ)
    robot.send(Goto(1, np.radians([0.0, -30.0, 90.0, 30.0, 0.0, -4.0]), None, "minjerk", False))
    robot.cycles(150)
    robot.send(LayerStart(2, compose.oscillator(["gripper"], math.radians(6.0), period_s=1.5), 1.0, 0.3))
    robot.cycles(30)
    gripper = [g[1][5] for g in robot.goals]
    for _ in range(200):  # on to the wave's trough: below where the moves may go
        if gripper[-1] < math.radians(-9.0):
            break
        robot.cycles(1)
        gripper.append(robot.goals[-1][1][5])
    assert gripper[-1] < math.radians(-9.0)
    robot.stall_s = 0.2
    robot.cycles(200)
    assert not any(isinstance(reply, Fault) for reply in robot.line.replies), robot.line.replies
    t, q = np.array([g[0] for g in robot.goals]), np.array([g[1] for g in robot.goals])
    limits = robot.limits
    assert np.all(q >= limits.min_rad - 1e-9) and np.all(q <= limits.max_rad + 1e-9)
    assert keeps_limits(limits, RATE_HZ, t, q)
    assert 2 not in dict(robot.reports())  # the layer goes on
    assert np.ptp(q[-60:, 5]) > math.radians(6.0)  # waving again
    robot.close()


def test_a_timed_move_held_up_twice_says_both_in_its_report() -> None:
    """A timed goto the host stalled just before it began, and again while it was being taken
    up after that: the move back after the second gap (a move as fast as allowed, to where the
    first one was taking it) got there sooner and pulled the rest of it earlier, uncounted, so
    the note said it ended twice as late as it did. Its report now ran its duration and just
    what the gaps held it up by."""
    robot = SteppedRobot(PAN_TILT, RATE_HZ)
    robot.cycles(5)
    robot.send(Goto(1, np.radians([50.0, 10.0]), 1.0, "minjerk", False))
    robot.stall_s = 0.2  # at once: the gap comes before the move's switch time
    robot.cycles(3)
    robot.stall_s = 0.1  # and again while it is taken up from rest
    robot.cycles(200)
    robot.close()
    report = dict(robot.reports())[1]
    later = sum(float(x) for x in _LATER.findall(report.note))
    assert report.outcome == Outcome.COMPLETED and later > 0.05, report
    assert math.isclose(report.duration_s, 1.0 + later, abs_tol=1.5 / RATE_HZ), report


def test_a_plan_never_switches_in_before_the_last_one_taken() -> None:
    """A plan's switch time is its lead ahead, and the lead shrinks after a slow plan: the next
    plan switched in before the last one, under pieces of the move that one had replaced (told
    so), which was replaced a second time."""
    robot = SteppedRobot(PAN_TILT, RATE_HZ)
    robot.send(Goto(1, np.radians([80.0, 30.0]), None, "minjerk", False))
    robot.cycles(10)
    robot.worker.lead_s = 0.2  # as after a slow plan
    robot.send(Goto(2, np.radians([-40.0, 0.0]), None, "minjerk", False))
    robot.cycles(1)
    robot.worker.lead_s = 0.03  # planning is quick again
    robot.send(Goto(3, np.radians([10.0, 10.0]), None, "minjerk", False))
    robot.cycles(150)
    robot.close()
    said = robot.reports()
    assert sorted(move_id for move_id, _ in said) == [1, 2, 3], said


def test_a_layer_started_after_a_stop_ends_when_the_robot_closes() -> None:
    """A stop, then a layer: the session was still "stopping" from the stop, so the close did
    not stop again, and the layer went on moving the robot: the loop never ended."""
    arm = PROFILES / "arm" / "robot.toml"
    robot = SteppedRobot(arm, RATE_HZ)
    robot.send(Stop(1))
    robot.cycles(3)
    robot.send(LayerStart(2, compose.oscillator(["base_yaw"], math.radians(2.0), period_s=1.5), 0.5, 0.3))
    robot.cycles(50)
    robot.close()  # within 30 s of loop time, or it raises
    said = dict(robot.reports())
    assert said[2].outcome == Outcome.CANCELLED, said
