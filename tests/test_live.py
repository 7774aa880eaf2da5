"""The live robot: motionkit.connect, judged by what the emulated chain received (its trace)."""

from __future__ import annotations

import contextlib
import math
import re
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.live import connect
from tests.clirun import invoke
from tests.judge import goal_writes, judge
from tests.paths import HEXAPOD, PAN_TILT, ROOT


def goals_on_the_wire(trace: Path, robot: mk.profiles.robot.Robot) -> tuple[np.ndarray, np.ndarray]:
    """Every Goal Position sync write after torque came on: arrival times (s) and joint angles (rad)."""
    goals = goal_writes(trace)
    ticks = np.array([[g["values"][str(j.id)] for j in robot.joints] for g in goals], dtype=np.float64)  # type: ignore[index]
    angles = np.array([j.from_ticks(ticks[:, k]) for k, j in enumerate(robot.joints)]).T
    return np.array([g["t_s"] for g in goals], dtype=np.float64), angles


@pytest.mark.realtime
def test_a_goto_replaced_mid_motion_blends_and_the_first_says_replaced(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        first = head.goto(pose_deg={"pan": 60.0}, duration_s=1.0)
        while head.state().velocities_rad_s[0] < math.radians(60):  # well under way
            time.sleep(0.01)
        second = head.goto(pose_deg={"pan": -40.0, "tilt": 20.0})
        done = second.wait(10.0)
        assert first.wait(1.0).outcome == "replaced"
        assert done.outcome == "completed", done
        np.testing.assert_allclose(np.degrees(head.state().positions_rad), [-40.0, 20.0], atol=0.01)
    assert judge(trace, log, robot) > 50
    assert head.report.outcome == "stopped" and head.report.message == "closed by the script"


@pytest.mark.realtime
def test_set_target_at_50_hz_follows_a_moving_target(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        for k in range(100):  # 2 s of a target circling at 0.5 Hz, sent at 50 Hz
            phase = 2 * math.pi * 0.5 * k / 50
            head.set_target(pose_deg=[30 * math.cos(phase), 15 * math.sin(phase)])
            time.sleep(0.02)
        head.stop()
        measured = head.state().measured_positions_rad
    _, q = goals_on_the_wire(trace, robot)
    judge(trace, log, robot)
    swept = np.degrees(q.max(axis=0) - q.min(axis=0))
    assert swept[0] > 40 and swept[1] > 20  # it followed the circle, not stood still
    assert np.all(np.isfinite(measured))


@pytest.mark.realtime
def test_play_then_an_immediate_play_of_another_motion(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(HEXAPOD)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as hexapod:
        tripod = hexapod.play(ROOT / "profiles" / "hexapod" / "tripod.toml", loops=None)
        time.sleep(1.5)
        ripple = hexapod.play(ROOT / "profiles" / "hexapod" / "ripple.toml", loops=1)
        report = ripple.wait(30.0)
        assert tripod.wait(1.0).outcome == "replaced"
        assert report.outcome == "completed", report
    assert judge(trace, log, robot) > 100


@pytest.mark.realtime
def test_cancel_mid_move_stops_smoothly_and_holds(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        move = head.goto(pose_deg={"pan": 80.0, "tilt": -40.0}, duration_s=2.0, ease="linear")
        while head.state().velocities_rad_s[0] < math.radians(30):
            time.sleep(0.01)
        move.cancel()
        report = move.wait(10.0)
        assert report.outcome == "cancelled", report
        held = head.state()
        assert np.abs(held.velocities_rad_s).max() < 1e-9
        assert 0.0 < math.degrees(held.positions_rad[0]) < 80.0  # stopped on the way, not at the target
    assert judge(trace, log, robot) > 10


@pytest.mark.realtime
def test_a_target_outside_the_limits_and_bad_arguments_are_refused_before_anything_moves() -> None:
    with connect(PAN_TILT, port="sim") as head:
        with pytest.raises(
            mk.LimitError, match=r"the target of joint tilt, 60.00 deg, is outside its limits -45.0..45.0 deg"
        ):
            head.goto(pose_deg={"tilt": 60.0})
        with pytest.raises(mk.InputError, match=r"no joint 'roll'; the joints are pan, tilt"):
            head.goto(pose_deg={"roll": 1.0})
        with pytest.raises(mk.InputError, match=r"unknown ease 'bounce'"):
            head.goto(pose_deg={"pan": 1.0}, duration_s=1.0, ease="bounce")
        assert head.goto(pose_deg={"pan": 10.0}).wait(10.0).outcome == "completed"


@pytest.mark.realtime
@pytest.mark.parametrize("ease", ["minjerk", "linear", "ease-in-out", "cartoon"])
def test_every_ease_arrives_on_the_servo_model_in_real_time(ease: str) -> None:
    with connect(PAN_TILT, port="sim") as head:
        report = head.goto(pose_deg=[30.0, -10.0], duration_s=0.6, ease=ease).wait(10.0)
        assert report.outcome == "completed", report
        assert report.duration_s >= 0.6 - 0.02
        state = head.state()
    np.testing.assert_allclose(np.degrees(state.positions_rad), [30.0, -10.0], atol=0.01)
    assert np.all(np.abs(np.degrees(state.measured_positions_rad) - [30.0, -10.0]) < 3.0)  # the model followed


@pytest.mark.realtime
def test_a_busy_script_thread_does_not_hold_the_loop_up(tmp_path: Path) -> None:
    """The script's thread holds the interpreter's lock in long stretches (a sum over a big
    range is one C call); the loop, in its own process, goes on sending goals all the while.
    Judged by the emulator's trace: no pause in the goals near as long as one stretch."""
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(HEXAPOD)
    stretches: list[float] = []

    def busy() -> None:
        for _ in range(3):
            began = time.monotonic()
            sum(range(20_000_000))
            stretches.append(time.monotonic() - began)

    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as hexapod:
        hexapod.play(ROOT / "profiles" / "hexapod" / "tripod.toml", loops=None)
        time.sleep(0.5)
        worker = threading.Thread(target=busy)
        worker.start()
        worker.join()
    t, _ = goals_on_the_wire(trace, robot)
    longest = float(np.diff(t).max())
    assert min(stretches) > 0.2  # each stretch held the lock that long
    assert longest < 0.5 * min(stretches), (longest, stretches)
    assert judge(trace, log, robot) > 100


@pytest.mark.realtime
def test_bench_live_prints_the_idle_the_busy_and_the_in_thread_runs() -> None:

    result = invoke(["bench", "live", "--seconds", "1", "--no-scenarios", "--soak", "2"])
    assert result.exit_code == 0, result.output
    rows = [line for line in result.stdout.splitlines() if line.startswith(("live,", "in a thread"))]
    assert [r[:26].strip() for r in rows] == [
        "live, script idle",
        "live, script busy",
        "live, 1000 commands/s",
        "in a thread, script busy",
    ]
    for row in rows:
        cycles, missed = (int(v) for v in row[26:].split()[1:3])
        assert cycles > 100 and missed >= 0  # each ran, and counted what it missed
    soak = next(line for line in result.stdout.splitlines() if line.startswith("soak "))
    assert re.match(r"soak \d+ s: loop [0-9.]+ MB \([+-][0-9.]+ MB/h\), script [0-9.]+ MB", soak), soak


@pytest.mark.realtime
def test_the_fault_scenarios_of_bench_live_end_as_they_should() -> None:
    """Each scenario's outcome, its timing and the accelerations its goals imply: a replace
    while fast and a burst complete, a 0.3 s stall makes the move end about that much later,
    never earlier, a choke ends in the fault that says the host cannot keep the rate, and a
    tracker and a puppet session (a real leader chain, emulated, moved by hand) stream through
    20 stalls of the loop's process without a fault."""
    from motionkit.bench.live import scenario_rows

    rows = {r.scenario: r for r in scenario_rows()}
    assert rows["replace while fast"].outcome == "completed"
    assert rows["burst of 100 commands"].outcome == "completed"
    assert rows["stall 0.3 s"].outcome == "completed" and rows["stall 0.3 s"].late_s >= 0.25
    assert "the host cannot keep 100 Hz" in rows["choke 25 of 35 ms"].outcome
    for stream in ("tracker", "puppet"):  # set_target at 60 Hz, or a leader's at 50 Hz, through the stalls: no fault
        through = rows[f"{stream}, 20 stalls"]
        assert through.outcome == "completed" and through.gaps >= 10, through
        assert rows[f"{stream}, no stall"].outcome == "completed"
    for row in rows.values():
        assert row.worst_acceleration <= 1.0 + 1e-6, row  # within the limit between gaps


@pytest.mark.realtime
def test_a_servo_fault_ends_in_the_smooth_stop_and_is_raised_from_the_next_wait(tmp_path: Path) -> None:
    """An overload on servo 1 (pan) 1 s into the session: the loop stops the chain smoothly, and
    the script hears of it as the ServoError it is, from wait() and from any later call."""
    from motionkit.errors import ServoError

    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace), "--hardware-error", "1:0x20@1"], log=log) as head:
        scan = head.play(ROOT / "profiles" / "pan-tilt" / "scan.toml", loops=None)
        with pytest.raises(ServoError, match=r"joint pan: overload error"):
            scan.wait(30.0)
        with pytest.raises(ServoError):
            head.goto(pose_deg={"pan": 0.0})
    assert head.report.outcome == "fault"
    judge(trace, log, robot)


# ------------------------------------------------------------- liveness and errors by kind
def in_a_thread(call: object, seconds: float) -> tuple[BaseException | None, float]:
    """Run ``call`` in a thread for at most ``seconds``: what it raised (None if it returned)
    and how long it took; a call still running then fails the test (it would hang forever)."""
    outcome: list[BaseException | None] = []

    def target() -> None:
        try:
            call()  # type: ignore[operator]
            outcome.append(None)
        except BaseException as err:  # the test looks at whatever it was
            outcome.append(err)

    began = time.monotonic()
    worker = threading.Thread(target=target, daemon=True)
    worker.start()
    worker.join(seconds)
    assert not worker.is_alive(), f"still waiting after {seconds} s"
    return outcome[0], time.monotonic() - began


@pytest.mark.realtime
def test_a_killed_loop_process_is_an_error_within_a_second_for_every_call() -> None:
    """The loop process killed (as an out-of-memory kill would) in the middle of a move: wait()
    without a timeout, wait(8), state(), done and goto all raise PlayError naming the signal,
    each within a second; none hangs, none says "still running"."""
    import os
    import signal

    head = connect(PAN_TILT, port="sim")
    try:
        move = head.goto(pose_deg={"pan": 60.0}, duration_s=3.0)
        time.sleep(0.3)
        os.kill(head._process.pid, signal.SIGKILL)
        head._process.wait(10.0)
        for call in (
            move.wait,
            lambda: move.wait(8.0),
            head.state,
            lambda: move.done,
            lambda: head.goto(pose_deg=[0, 0]),
        ):
            raised, took = in_a_thread(call, 5.0)
            assert isinstance(raised, mk.PlayError), raised
            assert "the live robot's loop process died (killed by SIGKILL)" in str(raised)
            assert took < 1.0, took
    finally:
        head.close()


@pytest.mark.realtime
def test_a_loop_process_asked_to_end_stops_smoothly_and_says_so(tmp_path: Path) -> None:
    """SIGTERM to the loop's process (a service stopped, the group signalled): the move under way
    ends with the robot, the servos come to rest within the limits, and every later call says
    the robot is closed and why."""
    import os
    import signal

    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        move = head.goto(pose_deg={"pan": 60.0}, duration_s=2.0)
        time.sleep(0.5)
        os.kill(head._process.pid, signal.SIGTERM)
        report = move.wait(10.0)
        assert report.outcome == "cancelled" and report.message == "the robot was closed", report
        said = ""  # the loop's last word (Closed) follows the move's report: on a loaded machine, later
        deadline = time.monotonic() + 10.0
        while not said and time.monotonic() < deadline:
            try:
                head.state()
                time.sleep(0.05)
            except mk.MotionkitError as err:
                said = str(err)
        assert said == "the live robot is closed (the loop's process received SIGTERM)", said
    assert head.report.outcome == "stopped" and head.report.message == "the loop's process received SIGTERM"
    assert judge(trace, log, robot) > 30  # the stop on the wire kept the limits


@pytest.mark.realtime
def test_bad_arguments_are_input_errors_and_limits_are_limit_errors() -> None:
    with connect(PAN_TILT, port="sim") as head:
        bad = [
            (lambda: head.goto(pose_deg={"roll": 1.0}), r"no joint 'roll'; the joints are pan, tilt"),
            (lambda: head.goto(pose_deg=[1.0, 2.0, 3.0]), r"a pose needs 2 angles, one per joint \(pan, tilt\); got 3"),
            (lambda: head.goto(pose_deg={"pan": 1.0}, duration_s=1.0, ease="bounce"), r"unknown ease 'bounce'"),
            (
                lambda: head.goto(pose_deg={"pan": 1.0}, duration_s=-1.0),
                r"duration_s must be a number of seconds in \(0, 10000\], got -1.0",
            ),
            (lambda: head.goto(pose_deg={"pan": 1.0}, duration_s=1e300), r"duration_s must be .* got 1e\+300"),
            (lambda: head.goto(pose_deg={"pan": "x"}), r"pose_deg of pan must be a number, got 'x'"),
            (lambda: head.goto(), r"give the target as positions_rad or as pose_deg"),
            (
                lambda: head.play(ROOT / "profiles" / "pan-tilt" / "scan.toml", loops=2.5),
                r"loops must be a whole number .* got 2.5",
            ),
            (
                lambda: head.play(ROOT / "profiles" / "pan-tilt" / "scan.toml", loops=0),
                r"loops must be a whole number >= 1 .* got 0",
            ),
        ]
        for call, message in bad:
            with pytest.raises(mk.InputError, match=message):
                call()
        with pytest.raises(
            mk.LimitError, match=r"the target of joint tilt, 60.00 deg, is outside its limits -45.0..45.0 deg"
        ):
            head.goto(pose_deg={"tilt": 60.0})
        done = head.goto(pose_deg={"pan": 5.0})
        done.wait(10.0)
        cancelled = head.goto(pose_deg={"pan": 80.0}, duration_s=2.0)
        time.sleep(0.2)
        cancelled.cancel()
        report = cancelled.wait(10.0)
        assert report.outcome == "cancelled" and not report.ok  # ok means completed
        assert done.wait().ok
    with pytest.raises(mk.InputError, match=r"rate_hz must be a positive number of hertz, got -1"):
        connect(PAN_TILT, port="sim", rate_hz=-1)


@pytest.mark.realtime
def test_connect_plays_the_robot_object_it_is_given() -> None:
    """A Robot changed in the script (pan at 30 deg/s, a tenth of its file's speed) is the
    robot the loop plays: a move of 30 deg as fast as allowed takes over a second."""
    import dataclasses

    robot = mk.load_robot(PAN_TILT)
    pan = dataclasses.replace(robot.joints[0], max_velocity_rad_s=math.radians(30.0))
    slow = dataclasses.replace(robot, joints=(pan, robot.joints[1]))
    with connect(slow, port="sim") as head:
        report = head.goto(pose_deg={"pan": 30.0}).wait(10.0)
    assert report.outcome == "completed"
    assert report.duration_s > 1.0, report


# --------------------------------------------------------------- timing is a promise
def loop_process(head: mk.LiveRobot) -> int:
    return int(head._process.pid)


@pytest.mark.realtime
def test_a_burst_of_queued_gotos_does_not_cut_the_move_under_way_short(tmp_path: Path) -> None:
    """A fast timed move (pan -80 -> 80 deg in 0.8 s), and 40 gotos queued behind it while it
    is at full speed. Planned inside the cycle they once held the loop up 100 ms: the servos
    were taken at rest there (a dead stop from 200 deg/s) and the rest of the move was replaced
    by a faster one. Planned beside the loop, the move runs its whole 0.8 s, and so does each
    queued one."""
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace), "--start-deg=-80,0"], log=log) as head:
        fast = head.goto(pose_deg={"pan": 80.0}, duration_s=0.8, ease="linear")
        while head.state().velocities_rad_s[0] < math.radians(150):
            time.sleep(0.002)
        queued = [head.goto(pose_deg={"tilt": 2.0 * (k % 3)}, duration_s=0.1, queue=True) for k in range(40)]
        first = fast.wait(30.0)
        reports = [q.wait(30.0) for q in queued]
    stretched = re.search(r"stretched from 0.800 s to ([0-9.]+) s", first.note)  # its ramps keep the limits
    asked = 0.8 if stretched is None else float(stretched.group(1))
    assert first.outcome == "completed" and first.duration_s >= asked - 0.011, first
    assert all(r.outcome == "completed" for r in reports), reports
    moved = [r for r in reports if r.message == "arrived"]
    assert moved and all(r.duration_s >= 0.1 - 0.011 for r in moved), moved
    assert judge(trace, log, robot) > 100


@pytest.mark.realtime
def test_a_pause_of_the_loop_shifts_a_timed_move_later_and_never_shortens_it(tmp_path: Path) -> None:
    """The loop process stopped for 40 ms in the middle of a 3 s minjerk look: the look goes on
    from where the servos stood and ends later by about the pause, not 1.5 s early."""
    import os
    import signal

    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        look = head.goto(pose_deg={"pan": 60.0, "tilt": 20.0}, duration_s=3.0)
        time.sleep(1.5)
        os.kill(loop_process(head), signal.SIGSTOP)
        time.sleep(0.04)
        os.kill(loop_process(head), signal.SIGCONT)
        report = look.wait(30.0)
        state = head.state()
    assert report.outcome == "completed", report
    assert 3.0 - 0.011 <= report.duration_s <= 3.0 + 0.6, report
    assert "s later than planned: the loop was held up" in report.note, report  # never silently
    np.testing.assert_allclose(np.degrees(state.positions_rad), [60.0, 20.0], atol=1e-6)
    assert head.report.gaps >= 1  # the pause was real, and the loop saw it
    assert judge(trace, log, robot) > 100


def choke(pid: int, stopped_s: float, period_s: float, until: threading.Event) -> threading.Thread:
    """A thread that holds process ``pid`` stopped ``stopped_s`` of every ``period_s`` (as a
    machine busy with other work would) until ``until`` is set; it leaves it running."""
    import os
    import signal

    def run() -> None:
        while not until.is_set():
            os.kill(pid, signal.SIGSTOP)
            time.sleep(stopped_s)
            os.kill(pid, signal.SIGCONT)
            time.sleep(period_s - stopped_s)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


@pytest.mark.realtime
def test_a_choked_loop_ends_in_a_fault_that_says_the_host_cannot_keep_the_rate(tmp_path: Path) -> None:
    """The loop held up 25 ms of every 35 ms: no single gap is long, but every cycle is one, and
    a 1 s move once never arrived and wait() never returned. Now the loop sees it cannot keep
    its rate (the rate it achieves, 30 to 60 goals a second by the machine, is in
    state().rate_hz; gaps come every cycle), and stops smoothly with a fault that says why, well
    within 12 s; every goal on the wire keeps the limits."""
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    over = threading.Event()
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        move = head.goto(pose_deg={"pan": 60.0}, duration_s=1.0)
        worker = choke(loop_process(head), 0.025, 0.035, over)
        began = time.monotonic()
        rates: list[float] = []
        message = "still running after 15 s"
        try:
            while time.monotonic() - began < 15.0:
                try:
                    move.wait(0.5)
                    message = "completed"
                    break
                except TimeoutError:
                    rates.append(head.state().rate_hz)
        except mk.PlayError as err:
            message = str(err)
        finally:
            over.set()
            worker.join()
        took = time.monotonic() - began
    assert "the host cannot keep 100 Hz" in message, message
    assert took < 12.0, took
    assert any(r < 90.0 for r in rates), rates  # the script could see it coming: well under 100 Hz
    assert head.report.outcome == "fault"
    judge(trace, log, robot)


# --------------------------------------------------------------------- queue edits
@pytest.mark.realtime
def test_cancelling_the_middle_of_a_queue_plans_what_follows_from_where_it_now_starts(tmp_path: Path) -> None:
    """a -> b -> c queued, b cancelled while a runs: c was planned from b's end, and once
    faulted the robot (6000 deg/s). Now c is planned again from a's end: a and c complete, b
    says it was cancelled before it began, and every goal keeps the limits."""
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        a = head.goto(pose_deg={"pan": 40.0}, duration_s=0.8)
        b = head.goto(pose_deg={"pan": -60.0}, duration_s=0.5, queue=True)
        c = head.goto(pose_deg={"tilt": 20.0}, duration_s=0.5, queue=True)
        time.sleep(0.3)
        b.cancel()
        reports = [m.wait(10.0) for m in (a, b, c)]
        final = head.state().positions_rad
    assert [r.outcome for r in reports] == ["completed", "cancelled", "completed"], reports
    assert reports[1].message == "cancelled before it began" and reports[1].duration_s == 0.0
    assert reports[2].duration_s >= 0.5 - 0.011
    np.testing.assert_allclose(np.degrees(final), [40.0, 20.0], atol=1e-6)  # b's -60 never happened
    assert judge(trace, log, robot) > 50


@pytest.mark.realtime
def test_cancelling_the_move_under_way_stops_it_and_the_queue_goes_on_from_rest() -> None:
    with connect(PAN_TILT, port="sim") as head:
        a = head.goto(pose_deg={"pan": 80.0}, duration_s=2.0, ease="linear")
        b = head.goto(pose_deg={"tilt": -20.0}, duration_s=0.4, queue=True)
        while head.state().velocities_rad_s[0] < math.radians(30):
            time.sleep(0.005)
        a.cancel()
        first, second = a.wait(10.0), b.wait(10.0)
        final = head.state().positions_rad
    assert first.outcome == "cancelled" and first.message == "stopped smoothly", first
    assert second.outcome == "completed" and second.duration_s >= 0.4 - 0.011, second
    assert 0.0 < math.degrees(final[0]) < 80.0  # pan stopped on the way and stays there
    assert math.degrees(final[1]) == pytest.approx(-20.0, abs=1e-6)


@pytest.mark.realtime
def test_after_a_stop_the_joints_a_goto_does_not_name_stay_where_they_stopped() -> None:
    """stop() mid-move, then a goto of tilt alone: pan stays where the stop left it (it once
    went on to the target of the move that was stopped)."""
    with connect(PAN_TILT, port="sim") as head:
        head.goto(pose_deg={"pan": 80.0}, duration_s=2.0, ease="linear")
        while head.state().velocities_rad_s[0] < math.radians(30):
            time.sleep(0.005)
        head.stop()
        stopped = head.state().positions_rad[0]
        head.goto(pose_deg={"tilt": 10.0}).wait(10.0)
        final = head.state().positions_rad
    assert math.degrees(stopped) < 70.0
    assert final[0] == pytest.approx(stopped, abs=1e-9)
    assert math.degrees(final[1]) == pytest.approx(10.0, abs=1e-6)


@pytest.mark.realtime
def test_reports_after_a_pause_of_the_loop_carry_what_ran() -> None:
    """Queued moves, and the loop stopped 0.1 s during the first: each report's duration is at
    least its own duration (it once said 0.0 s for moves that ran 0.4 s)."""
    import os
    import signal

    with connect(PAN_TILT, port="sim") as head:
        moves = [head.goto(pose_deg={"pan": p}, duration_s=0.4, queue=True) for p in (20.0, -20.0, 10.0)]
        time.sleep(0.2)
        os.kill(loop_process(head), signal.SIGSTOP)
        time.sleep(0.1)
        os.kill(loop_process(head), signal.SIGCONT)
        reports = [m.wait(10.0) for m in moves]
    assert all(r.outcome == "completed" for r in reports), reports
    assert all(0.4 - 0.011 <= r.duration_s <= 0.4 + 0.5 for r in reports), reports


@pytest.mark.realtime
def test_scan_and_a_second_bus_are_refused_a_port_a_robot_plays_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``motionkit scan --port P`` while a robot plays on P once ignored the lock, set the line
    to 57600 baud and killed the session; a second bus's open flushed the first's answers. Both
    are now refused ("port busy") before they touch the line, and the session plays on."""
    from motionkit.bus.dynamixel import DynamixelBus
    from tests.clirun import run

    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        move = head.goto(pose_deg={"pan": 50.0}, duration_s=1.5)
        time.sleep(0.3)
        device = head.port.rsplit(" at ", 1)[-1]  # "an emulated pan-tilt at /dev/pts/N"
        code, out, err = run(capsys, "scan", "--port", device)
        assert code == 2, out + err
        assert f"port busy: another program (another motionkit?) has {device} open" in err
        with pytest.raises(mk.PortError, match=r"port busy"):
            DynamixelBus(robot, device).__enter__()
        report = move.wait(10.0)
    assert report.outcome == "completed", report
    assert head.report.outcome == "stopped"
    assert judge(trace, log, robot) > 50


@pytest.mark.realtime
def test_a_strict_timed_move_is_refused_where_the_limits_need_more_time_and_the_cartoon_takes_its_amount() -> None:
    with connect(PAN_TILT, port="sim") as head:
        strict = head.goto(pose_deg={"pan": 80.0}, duration_s=0.2, strict=True)  # 80 deg in 0.2 s: too fast
        with pytest.raises(mk.LimitError, match=r"strict timing: the minjerk move cannot be kept as asked: stretched"):
            strict.wait(10.0)
        assert head.state().positions_rad[0] == 0.0  # nothing moved
        loose = head.goto(pose_deg={"pan": 80.0}, duration_s=0.2).wait(10.0)
        assert "stretched from 0.200 s" in loose.note and loose.duration_s > 0.2
        head.goto(pose_deg={"pan": 0.0}).wait(10.0)
        big = head.goto(pose_deg={"pan": 40.0}, duration_s=2.0, ease="cartoon", amount=0.3)
        lowest = 0.0
        while not big.done:
            lowest = min(lowest, math.degrees(head.state().positions_rad[0]))
            time.sleep(0.005)
        assert big.wait().outcome == "completed" and big.wait().note == ""
        assert -12.5 < lowest < -11.0  # 30 % of the 40 deg back first (the default is 8 %: -3.2)
        with pytest.raises(mk.InputError, match=r"amount is the cartoon ease's"):
            head.goto(pose_deg={"pan": 0.0}, duration_s=1.0, amount=0.3)


@pytest.mark.realtime
def test_play_at_a_speed_from_a_start_time_is_proven_first_and_keeps_the_limits(tmp_path: Path) -> None:
    """The 8 s scan turned to start 2 s in, at twice the speed: one period of it is about 4 s,
    judged on the wire; too fast for the limits is a LimitError before anything moves."""
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    scan = ROOT / "profiles" / "pan-tilt" / "scan.toml"
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        with pytest.raises(mk.LimitError, match=r"breaks the robot's limits at speed 50"):
            head.play(scan, speed=50.0)
        with pytest.raises(mk.InputError, match=r"speed must be within 0.01..100, got 0"):
            head.play(scan, speed=0)
        report = head.play(scan, speed=2.0, start_s=2.0).wait(30.0)
    assert report.outcome == "completed", report
    assert 3.9 <= report.duration_s < 6.0, report  # 8 s of scan at double speed, and the blend in
    assert judge(trace, log, robot) > 200


@pytest.mark.realtime
def test_a_recorded_session_saves_reduced_keyframes_that_load_check_and_replay(tmp_path: Path) -> None:
    """The scan played at twice the speed, recorded at 100 Hz: the file keeps the keyframes a
    natural spline needs to pass within 0.5 deg of every sample, checks, and plays back."""
    robot = mk.load_robot(PAN_TILT)
    scan = ROOT / "profiles" / "pan-tilt" / "scan.toml"
    out = tmp_path / "recorded.toml"
    with connect(robot) as head:
        with head.record(rate_hz=100.0) as recording:
            head.play(scan, speed=2.0).wait(30.0)
        document = recording.save(out, tolerance_deg=0.5)
        t, samples = recording.times_s, recording.positions_rad
        assert document["ok"], document["violations"]
        saved = mk.load_motion(out)
        assert 2 <= saved.times_s.size < t.size // 3  # a smooth session needs few of its samples
        stretch = document["stretched_by"]  # > 1 where the spline rounded a stop's corner too sharply
        assert stretch >= 1.0
        assert np.abs(saved.curve()(t * stretch) - samples).max() <= math.radians(0.5)
        assert head.play(out).wait(30.0).outcome == "completed"
    with pytest.raises(mk.InputError, match=r"rate_hz must be within 1..1000, got 0"):
        head.record(rate_hz=0)


@pytest.mark.realtime
def test_a_take_with_a_stall_keeps_its_time_away_from_it(tmp_path: Path) -> None:
    """One 60 ms stop of the loop's process mid-move: the commanded state stops dead there, and
    the saved take used to play 3.0 x the session's length (slowed as a whole). Now the gap
    alone is given time (said in the file and the check), and away from it the take keeps the
    session's own: within 1 % of its length."""
    import os
    import signal
    import tomllib

    out = tmp_path / "take.toml"
    with connect(PAN_TILT, port="sim") as head:
        with head.record(rate_hz=50.0) as recording:
            for k in range(6):
                head.goto(pose_deg={"pan": 60.0 * (-1) ** k, "tilt": 20.0 * (-1) ** k})
                time.sleep(0.5)
                if k == 2:
                    os.kill(loop_process(head), signal.SIGSTOP)
                    time.sleep(0.06)
                    os.kill(loop_process(head), signal.SIGCONT)
            time.sleep(0.5)
        document = recording.save(out)
        session = float(recording.times_s[-1])
    assert document["ok"], document["violations"]
    slowed = document["slowed_at_gaps"]
    assert slowed and all(0.0 < g["extra_s"] < 1.0 for g in slowed), slowed
    keys = tomllib.loads(out.read_text(encoding="utf-8"))["keyframe"]
    take = keys[-1]["t_s"] / document["stretched_by"] - sum(g["extra_s"] for g in slowed)
    assert abs(take - session) <= 0.01 * session, (take, session, document["stretched_by"], slowed)
    assert document["stretched_by"] < 1.02
    assert "more after the gap in the goals at" in out.read_text(encoding="utf-8")


@pytest.mark.realtime
def test_a_breathing_layer_beside_a_goto_is_in_the_goals_and_fades_out(tmp_path: Path) -> None:
    """A breath on the tilt while the head looks round: the goals on the wire carry both, keep
    every limit (the judge), and the layer's changes and end are reported; one that would break
    a limit is refused with the joint and the amounts."""
    from motionkit import compose

    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        breath = head.layer(compose.oscillator(("tilt",), math.radians(5.0), 1.2), fade_in_s=0.5)
        time.sleep(0.8)
        assert not breath.done
        look = head.goto(pose_deg={"pan": 50.0, "tilt": 10.0})
        assert look.wait(10.0).outcome == "completed"
        change = breath.set_weight(0.5, over_s=0.4).wait(5.0)
        assert change.outcome == "completed" and "easing to weight 0.5 over 0.4 s" in change.message
        too_much = head.layer(compose.oscillator(("pan",), math.radians(80.0), 0.5))
        with pytest.raises(mk.LimitError, match=r"the layer would break a limit: pan would reach"):
            too_much.wait(5.0)
        breath.fade_out(0.6)
        ended = breath.wait(5.0)
        assert ended.outcome == "completed" and ended.message.startswith("faded out"), ended  # (a gap may cut it short)
        np.testing.assert_allclose(np.degrees(head.state().positions_rad), [50.0, 10.0], atol=1e-3)
    t, q = goals_on_the_wire(trace, robot)
    assert judge(trace, log, robot) > 100
    before_look = q[(t > t[0] + 0.4) & (t < t[0] + 0.7), 1]
    assert np.ptp(np.degrees(before_look)) > 2.0  # the breath is on the wire before the look


@pytest.mark.realtime
def test_pause_resume_and_seek_on_a_live_robot_keep_the_limits_and_the_motions_timing(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "live.csv"
    robot = mk.load_robot(PAN_TILT)
    with connect(robot, emulator_args=["--trace", str(trace)], log=log) as head:
        scan = head.play(ROOT / "profiles" / "pan-tilt" / "scan.toml", loops=None)
        while head.progress()[0] < 1.0:
            time.sleep(0.01)
        assert head.pause().wait(5.0).outcome == "completed"
        paused_at, still = head.progress()[0], head.state().positions_rad
        time.sleep(0.3)
        assert np.array_equal(head.state().positions_rad, still) and not scan.done
        assert head.resume().wait(5.0).outcome == "completed"
        resumed = head.progress()[0]
        assert paused_at - 0.05 <= resumed <= paused_at + 0.2  # on from where it paused
        assert head.seek(0.2).wait(5.0).outcome == "completed"
        assert 0.2 <= head.progress()[0] <= 0.4
        with pytest.raises(mk.LimitError, match="nothing is paused to resume"):
            head.resume().wait(5.0)
        scan.cancel()
        assert scan.wait(5.0).outcome == "cancelled"
    assert judge(trace, log, robot) > 100


@pytest.mark.realtime
def test_a_loop_stopped_in_the_middle_of_publishing_is_said_not_waited_on() -> None:
    """The loop's process stopped while it wrote its state (the sequence count left odd): the
    script's state() spun on it for ever (seen when a loop process died beside two CPU burners:
    alive when asked, gone a moment later). Now it says so once the loop has not run for 2 s."""
    import os
    import signal

    head = connect(PAN_TILT, port="sim")
    pid = loop_process(head)
    try:
        os.kill(pid, signal.SIGSTOP)
        time.sleep(0.05)
        head._shared[0] += 1  # as a writer stopped half way leaves it
        said: list[BaseException] = []

        def ask() -> None:
            try:
                head.state()
            except BaseException as err:
                said.append(err)

        thread = threading.Thread(target=ask, daemon=True)
        thread.start()
        thread.join(10.0)
        assert not thread.is_alive(), "state() waits for ever on a half-written state"
        assert isinstance(said[0], mk.PlayError) and "in the middle of publishing" in str(said[0]), said
    finally:
        os.kill(pid, signal.SIGKILL)
        head._process.wait(10.0)
        with contextlib.suppress(mk.MotionkitError):
            head.close()


@pytest.mark.realtime
def test_a_loop_that_ended_in_a_fault_still_gives_its_report_to_close() -> None:
    """A stall past the servos' bus watchdog ends the loop in a fault, and its process ends by
    itself after sending its report. A close() that found the process gone read nothing more,
    so the report sent was lost (None, and `motionkit play` said the loop ended without one)."""
    import os
    import signal

    head = connect(PAN_TILT)  # the emulated chain: its servos have the bus watchdog
    pid = loop_process(head)
    time.sleep(0.5)  # the loop under way
    os.kill(pid, signal.SIGSTOP)
    time.sleep(0.8)
    os.kill(pid, signal.SIGCONT)
    head._process.wait(30.0)  # it ends by itself
    head.close()
    assert head.report is not None and head.report.outcome == "fault", head.report
    assert "watchdog" in head.report.message, head.report.message
