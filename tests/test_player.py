"""The player: safety on the servo model, and end to end through the real SDK to the emulator,
judged by what was sent (the emulator's trace) and the telemetry. (Its schedule is in
test_scheduler.py.)"""

from __future__ import annotations

import io
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.bus.sim import SimBus
from motionkit.errors import PlayError
from motionkit.player import Session, StopRequest, play
from motionkit.scheduler import FakeClock
from tests.judge import goal_writes, judge, log_rows
from tests.paths import ROOT
from tests.registers import X

TRIPOD = ROOT / "profiles" / "hexapod" / "tripod.toml"


# --------------------------------------------------------------- safety on the model
LOG_ROUNDING = math.radians(1e-4)  # the telemetry log writes degrees to 4 decimals
AT_REST = 0.01 * (2 * math.pi / 4096) / (1 / 200)  # under a hundredth of an encoder tick a period
DT = 1 / 200


def finite_differences(goals: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v = np.diff(goals, axis=0) / np.diff(t)[:, None]
    a = 2 * np.diff(v, axis=0) / (t[2:] - t[:-2])[:, None]
    return v, a


def within(values: np.ndarray, limit: np.ndarray, order: int) -> bool:
    """|values| within the limit, allowing for the log's rounding (order 1: velocity, 2: acceleration)."""
    return bool(np.all(np.abs(values) <= limit * (1 + 1e-6) + 2 * order * LOG_ROUNDING / DT**order))


def run_on_model(
    loops: int | None = 1, stop_at: float | None = None, start_deg: float = 7.0, **kwargs: object
) -> tuple[mk.PiecewisePolynomial, object, np.ndarray, np.ndarray, object]:
    motion = mk.load_motion(TRIPOD)
    clock = FakeClock()
    bus = SimBus(motion.robot, start_rad=np.full(18, math.radians(start_deg)), clock=clock.now)
    log = io.StringIO()
    stop = StopRequest()

    def progress(t: float, stats: object, worst: float) -> None:
        if stop_at is not None and t >= stop_at and not stop.requested:
            stop("test")

    with bus:
        report = play(
            motion.curve(),
            bus,
            motion.limits,
            200.0,
            loops,
            clock=clock,
            log=log,
            stop=stop,
            progress=progress,
            **kwargs,
        )  # type: ignore[arg-type]
    rows = log_rows(log.getvalue())
    data = np.array(rows, dtype=np.float64)
    t, goals = data[:, 1], np.radians(data[:, 3 : 3 + 18])
    return motion.curve(), report, t, goals, motion


def test_playback_starts_where_the_robot_is_and_keeps_every_limit() -> None:
    _, report, t, goals, motion = run_on_model(loops=2)
    assert report.outcome == "completed", report.message
    limits = motion.limits
    assert np.allclose(goals[0], math.radians(7.0), atol=2 * math.pi / 4096)  # no jump: the present pose, to a tick
    assert np.all(goals >= limits.min_rad) and np.all(goals <= limits.max_rad)
    v, a = finite_differences(goals, t)
    assert within(v, limits.max_velocity_rad_s, 1) and within(a, limits.max_acceleration_rad_s2, 2)
    assert np.abs(v[-1]).max() < AT_REST  # a loop that ends moving is brought to rest


@pytest.mark.realtime
def test_a_motion_that_ends_at_rest_ends_on_its_last_pose_not_a_stop_short_of_it() -> None:
    """The first tick past the end of a rest-to-rest motion follows a goal a cycle before the
    end, still moving a little: that is no reason for a stop (which would stop short of the last
    pose); the motion rests on its last pose."""
    from motionkit.eases import eased

    robot = mk.load_robot(ROOT / "profiles" / "pan-tilt" / "robot.toml")
    target = np.radians([30.0, -10.0])
    curve, _ = eased(np.zeros((3, 2)), target, robot.limits(), 0.6, "cartoon")  # to rest, briskly
    clock = FakeClock()
    log = io.StringIO()
    with SimBus(robot, clock=clock.now) as bus:
        report = play(curve, bus, robot.limits(), rate_hz=30.0, clock=clock, log=log)  # ticks that miss the end
    assert report.outcome == "completed", report.message
    rows = log_rows(log.getvalue())
    np.testing.assert_allclose(np.radians(np.array(rows[-1][3:5], dtype=np.float64)), target, atol=LOG_ROUNDING)


def test_a_stop_request_decelerates_to_rest_within_limits() -> None:
    _, report, t, goals, motion = run_on_model(loops=None, stop_at=1.3)
    assert report.outcome == "stopped" and report.ok
    v, a = finite_differences(goals, t)
    assert within(v, motion.limits.max_velocity_rad_s, 1) and within(a, motion.limits.max_acceleration_rad_s2, 2)
    assert np.abs(v[-1]).max() < AT_REST and t[-1] < 1.3 + 1.0


def test_a_speed_that_breaks_a_limit_is_refused_before_anything_moves() -> None:
    motion = mk.load_motion(TRIPOD)
    clock = FakeClock()
    bus = SimBus(motion.robot, clock=clock.now)
    with bus, pytest.raises(PlayError, match="at speed 2 the motion breaks its limits: .*nothing was sent"):
        play(motion.curve(), bus, motion.limits, speed=2.0, clock=clock)
    assert bus.goals_sent == 0


def test_a_start_outside_the_limits_is_refused() -> None:
    motion = mk.load_motion(TRIPOD)
    clock = FakeClock()
    start = np.zeros(18)
    start[0] = math.radians(80.0)  # coxa_lf is limited to 60
    bus = SimBus(motion.robot, start_rad=start, clock=clock.now)
    with bus, pytest.raises(PlayError, match="joint coxa_lf is at 80.0 deg, outside its limits -60..60"):
        play(motion.curve(), bus, motion.limits, clock=clock)


def test_a_hardware_error_stops_the_rest_of_the_chain_smoothly() -> None:
    motion = mk.load_motion(TRIPOD)
    clock = FakeClock()
    bus = SimBus(motion.robot, clock=clock.now)
    stop = StopRequest()

    def progress(t: float, stats: object, worst: float) -> None:
        if t >= 1.0 and not bus.errors.any():
            bus.raise_hardware_error("femur_rm", 0x20)

    with bus:
        report = play(motion.curve(), bus, motion.limits, loops=None, clock=clock, stop=stop, progress=progress)
    assert report.outcome == "fault" and not report.ok
    assert report.message.startswith("joint femur_rm: overload error")


def test_tracking_out_of_tolerance_stops_with_a_report() -> None:
    _, report, _, _, _ = run_on_model(loops=1, tracking_tolerance_rad=math.radians(0.5), tracking_window_s=0.05)
    assert report.outcome == "fault" and "lags its goal by" in report.message


# ------------------------------------------------------------ end to end on the emulator
def quantised_limits_hold(trace: Path, log: Path) -> int:
    """The tripod's goals on the wire, judged (see tests.judge.judge)."""
    return judge(trace, log, mk.load_motion(TRIPOD).robot)


def play_command(*args: str, motion: Path = TRIPOD) -> list[str]:
    """``motionkit play``, at 100 Hz unless the arguments say otherwise: what these tests judge is
    what was sent, and a machine that stalls for 10 ms now and then (a shared VM does, many times
    a minute) puts a 200 Hz player in the overload fault, rightly (the bench measures the rate)."""
    rate = [] if "--rate" in args else ["--rate", "100"]
    return [sys.executable, "-m", "motionkit", "play", str(motion), *rate, *args]


def run_play(*args: str, motion: Path = TRIPOD) -> subprocess.CompletedProcess[str]:
    """``motionkit play`` on the tripod gait (or ``motion``), to its end (bounded)."""
    return subprocess.run(play_command(*args, motion=motion), capture_output=True, text=True, timeout=120, check=False)


@pytest.mark.realtime
def test_play_on_the_emulated_chain_three_loops_from_a_random_start(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    start = ",".join(f"{v:.2f}" for v in rng.uniform(-20, 20, 18))
    trace, log = tmp_path / "trace.jsonl", tmp_path / "play.csv"
    done = run_play(
        "--loops",
        "3",
        "--log",
        str(log),
        "--trace",
        str(trace),
        f"--start-deg={start}",
    )
    assert done.returncode == 0, done.stderr
    assert "completed: the motion ran to its end" in done.stderr
    assert quantised_limits_hold(trace, log) > 100
    rows = [r for r in log.read_text(encoding="utf-8").splitlines() if r and not r.startswith("#")]
    assert float(rows[-1].split(",")[1]) > 3 * 1.2  # all three strides were played (skips or not)
    first = np.array(rows[1].split(","), dtype=np.float64)
    assert np.allclose(first[3 : 3 + 18], np.array(start.split(","), dtype=np.float64), atol=0.1)


@pytest.mark.realtime
def test_play_from_the_motions_own_first_pose_completes_on_the_emulated_chain(tmp_path: Path) -> None:
    """The pan-tilt scan starts at 0, 0, where the emulated chain stands: there is nothing to
    approach, and the motion starts at once."""
    scan = ROOT / "profiles" / "pan-tilt" / "scan.toml"
    log = tmp_path / "play.csv"
    done = run_play("--log", str(log), "--speed", "2", motion=scan)
    assert done.returncode == 0, done.stderr
    assert "completed: the motion ran to its end" in done.stderr
    assert "Traceback" not in done.stderr and "Warning" not in done.stderr
    rows = log_rows(log.read_text(encoding="utf-8"))
    assert float(rows[-1][1]) >= 4.0  # one whole loop of the scan, twice as fast


@pytest.mark.realtime
def test_the_cli_plays_the_same_motion_twice_in_a_row_on_one_chain() -> None:
    """Two ``motionkit play`` runs on one emulated chain (its port given): the second starts
    where the first left the head, the scan's own first pose or near it, and completes too."""
    from motionkit.emulator import Emulator

    scan = ROOT / "profiles" / "pan-tilt" / "scan.toml"
    with Emulator(ROOT / "profiles" / "pan-tilt" / "robot.toml") as emu:
        for _ in range(2):
            done = run_play("--port", emu.port, "--speed", "4", motion=scan)  # 2 s a play, inside the limits
            assert done.returncode == 0, done.stderr
            assert "completed: the motion ran to its end" in done.stderr


def test_the_same_motion_played_twice_in_a_row_completes_both_times() -> None:
    """The second play starts where the first ended: at the motion's own first pose (a loop's
    end is its start), which once failed with 'no approach to the first pose'."""
    motion = mk.load_motion(ROOT / "profiles" / "pan-tilt" / "scan.toml")
    clock = FakeClock()
    with SimBus(motion.robot, clock=clock.now) as bus:
        first = play(motion, bus, rate_hz=100.0, clock=clock)
        second = play(motion, bus, rate_hz=100.0, clock=clock)
    assert first.outcome == second.outcome == "completed", (first.message, second.message)
    assert second.goals_sent == pytest.approx(first.goals_sent, abs=60)


def wait_for_lines(log: Path, lines: int, timeout_s: float = 60.0) -> None:
    """Until the player's log holds ``lines`` lines (bounded: a hung player fails the test)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and (not log.exists() or log.read_text(encoding="utf-8").count("\n") < lines):
        time.sleep(0.1)


def start_playing_forever(log: Path, trace: Path, group: bool = False) -> subprocess.Popen[str]:
    """``motionkit play --forever`` on the tripod at 100 Hz (the rate is not what these tests are
    about, and half the default's CPU keeps them clear of the overload fault on a machine that
    slows for a while), logging and tracing, its output piped; in a process group of its own
    with ``group``, as a shell starts a command."""
    command = play_command("--forever", "--rate", "100", "--log", str(log), "--trace", str(trace))
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=group)


def assert_ended_at_rest(trace: Path, log: Path) -> None:
    """The tripod's stop came to rest: its last stretch of time (however long a loaded machine
    made it) covers at most a_max dt^2 / 2, in the log's goals (to their 1e-4 deg) and on the wire
    (to a tick: the last step of a stop rounds either way, so the last two goals sent may differ
    by one; once they were asked to be equal, and a CI run found them a tick apart)."""
    motion = mk.load_motion(TRIPOD)
    robot = motion.robot
    rows = log_rows(log.read_text(encoding="utf-8"))
    data = np.array(rows, dtype=np.float64)
    goals, t = np.radians(data[:, 3 : 3 + 18]), data[:, 1]
    settle = motion.limits.max_acceleration_rad_s2 * (t[-1] - t[-2]) ** 2 / 2
    assert np.all(np.abs(goals[-1] - goals[-2]) <= settle + 2 * math.radians(1e-4))
    last = goals_in(trace)[-2:]
    sent = np.array([[j.from_ticks(float(goal[str(j.id)])) for j in robot.joints] for goal in last])
    tick = np.array([j.model.rad_per_tick for j in robot.joints])
    assert np.all(np.abs(sent[1] - sent[0]) <= settle + tick + 1e-9)


@pytest.mark.realtime
def test_ctrl_c_mid_gait_decelerates_within_limits_and_exits_130(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "play.csv"
    process = start_playing_forever(log, trace)
    wait_for_lines(log, 150)  # well into the gait, judged by what it logged
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert "stopped: SIGINT received" in err
    assert quantised_limits_hold(trace, log) > 150
    assert_ended_at_rest(trace, log)


@pytest.mark.realtime
def test_sigterm_to_the_whole_group_stops_smoothly_and_exits_143(tmp_path: Path) -> None:
    """``timeout``, systemd and a closing session signal the command's whole process group, the
    loop's process too: it stops the servos smoothly and reports, as the command does. Once, the
    loop's process died at once and the command crashed ("internal error: AttributeError")."""
    trace, log = tmp_path / "trace.jsonl", tmp_path / "play.csv"
    process = start_playing_forever(log, trace, group=True)
    wait_for_lines(log, 150)  # well into the gait
    os.killpg(process.pid, signal.SIGTERM)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signal.SIGTERM, err
    assert "stopped: SIGTERM received" in err and "internal error" not in err, err
    assert quantised_limits_hold(trace, log) > 150  # the stop on the wire kept every limit
    assert_ended_at_rest(trace, log)


@pytest.mark.realtime
def test_a_loop_process_killed_under_play_is_one_line_and_exit_1(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "play.csv"
    process = start_playing_forever(log, trace)
    wait_for_lines(log, 150)
    os.kill(loop_process_of(process.pid), signal.SIGKILL)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 1, err
    assert "motionkit: the live robot's loop process died (killed by SIGKILL)" in err, err
    assert "internal error" not in err and "Traceback" not in err, err


def loop_process_of(pid: int) -> int:
    """The pid of the real-time loop's process that ``motionkit play`` (pid ``pid``) started
    (Linux: read from /proc)."""
    for entry in Path("/proc").iterdir():
        try:
            command = (entry / "cmdline").read_bytes()
            parent = next(line for line in (entry / "status").read_text().splitlines() if line.startswith("PPid:"))
        except (OSError, StopIteration):
            continue
        if b"motionkit.live_server" in command and int(parent.split()[1]) == pid:
            return int(entry.name)
    raise AssertionError(f"no loop process under {pid}")


def logged_rows(log: Path) -> int:
    return log.read_text(encoding="utf-8").count("\n") if log.exists() else 0


@pytest.mark.realtime
@pytest.mark.parametrize("stall_s", [0.3, 1.0])
def test_the_player_stopped_mid_gait_goes_on_from_where_the_servos_stand(tmp_path: Path, stall_s: float) -> None:
    """The player's loop process (``motionkit play`` runs it in a process of its own) stopped
    (SIGSTOP) mid-gait, as a loaded machine or a swapping laptop stops it, then let go. Judged
    by the goals on the wire: no pair of consecutive goals beyond the limits. Under the bus
    watchdog (0.5 s) the gait goes on, from where the servos stood; past it the servos have
    stopped themselves, and playback ends."""
    trace, log = tmp_path / "trace.jsonl", tmp_path / "play.csv"
    process = start_playing_forever(log, trace)
    wait_for_lines(log, 150)  # well into the gait
    loop = loop_process_of(process.pid)
    os.kill(loop, signal.SIGSTOP)
    time.sleep(stall_s)
    os.kill(loop, signal.SIGCONT)
    if stall_s < 0.5:
        wait_for_lines(log, logged_rows(log) + 100)  # the gait goes on
        process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    if stall_s < 0.5:
        assert process.returncode == 130, err
        assert "gap(s) in the goals" in err
    else:
        assert process.returncode == 1, err
        # which of the two says so depends on where the stop caught the loop: asleep between
        # cycles (its clock saw the silence) or inside a bus call (the silence ended when the
        # call returned, so the servos' own watchdog, read back, tells)
        assert (
            "longer than the servos' bus watchdog (0.5 s): they stopped by themselves" in err
            or "the servos' bus watchdog tripped (" in err
        ), err
    assert quantised_limits_hold(trace, log) > 150
    arrived = np.array([w["t_s"] for w in goal_writes(trace)])
    assert np.diff(arrived).max() >= 0.9 * stall_s  # the stall was real, and is in the trace


@pytest.mark.realtime
def test_a_host_stall_during_the_stop_ends_it_where_the_servos_stand(tmp_path: Path) -> None:
    """The loop held up mid-stop (its progress callback sleeps, as a stalled host would) on the
    emulated chain: the stop does not jump to where its ramp would be, and every pair of goals
    keeps the limits by the time between their sends."""
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.emulator import Emulator

    trace, log = tmp_path / "trace.jsonl", tmp_path / "play.csv"
    motion = mk.load_motion(TRIPOD)
    stop = StopRequest()
    stalled: list[float] = []
    with (
        Emulator(motion.robot.path, trace=trace) as emu,
        DynamixelBus(motion.robot, emu.port) as bus,
        log.open("w", encoding="utf-8") as out,
    ):

        def progress(t: float, stats: object, worst: float) -> None:
            if t > 1.5 and not stop.requested:
                stop("mid-gait")
            elif stop.requested and not stalled:
                stalled.append(t)
                time.sleep(0.2)  # the next goal goes out 0.2 s late: mid-stop

        report = play(motion, bus, rate_hz=100.0, loops=None, stop=stop, log=out, progress=progress)
    assert stalled
    assert report.outcome == "stopped" and report.gaps == 1, report.message
    assert quantised_limits_hold(trace, log) > 100
    before, last = goals_in(trace)[-2:]
    assert all(abs(before[i] - last[i]) <= 1 for i in last)  # at rest at the end


@pytest.mark.realtime
def test_the_emulator_stopped_during_the_stop_is_waited_out(tmp_path: Path) -> None:
    """The chain stalled past the SDK's timeout during the stop: the retries hold the loop while
    the servos hold their last goal, and the stop goes on from there, never jumping ahead."""
    report, trace, log = play_with_a_stalled_emulator(tmp_path, during_the_stop=True)
    assert report.outcome == "stopped" and report.gaps >= 1, report.message
    assert quantised_limits_hold(trace, log) > 100


def emulators_tracing_to(trace: Path) -> list[int]:
    """Pids of emulator processes writing ``trace`` (Linux: read from /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        try:
            command = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"emulate" in command and str(trace).encode() in command:
            found.append(int(entry.name))
    return found


@pytest.mark.realtime
def test_the_telemetry_log_is_readable_after_sigkill(tmp_path: Path) -> None:
    log, trace = tmp_path / "play.csv", tmp_path / "trace.jsonl"
    process = subprocess.Popen(
        play_command("--forever", "--log", str(log), "--trace", str(trace)),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    wait_for_lines(log, 200)
    assert emulators_tracing_to(trace)  # the emulated chain it plays on
    process.kill()
    process.wait(timeout=30)
    deadline = time.monotonic() + 20  # the emulator notices its parent is gone within a second
    while emulators_tracing_to(trace) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not emulators_tracing_to(trace), "the emulator outlived the player that started it"
    lines = log.read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith("# motionkit play: motion 'tripod'")
    body = [line for line in lines if not line.startswith("#")]
    assert body[0].startswith("cycle,scheduled_s,sent_s,coxa_lf_cmd_deg")
    whole = [line for line in body[1:] if line.count(",") == body[0].count(",")]
    assert len(whole) >= 150  # flushed as it went: at most the last fraction of a second is lost
    np.array([line.split(",") for line in whole], dtype=np.float64)  # every whole row parses


@pytest.mark.realtime
def test_the_bus_watchdog_is_armed_during_playback_and_cleared_after(tmp_path: Path) -> None:
    trace, log = tmp_path / "trace.jsonl", tmp_path / "play.csv"
    done = run_play(
        "--rate",
        "100",
        "--log",
        str(log),
        "--trace",
        str(trace),
    )
    assert done.returncode == 0, done.stderr
    records = [json.loads(line) for line in trace.read_text(encoding="utf-8").splitlines()]
    order = [(r.get("address"), r.get("values", {}).get("1")) for r in records if r["instruction"] == "sync_write"]
    watchdog = [value for address, value in order if address == X["Bus Watchdog"]]
    assert watchdog == [25, 0]  # 25 x 20 ms = 0.5 s while playing, then cleared
    on = order.index((X["Torque Enable"], 1))
    goals = [i for i, (address, _) in enumerate(order) if address == X["Goal Position"] and i > on]
    armed, cleared = (i for i, (address, _) in enumerate(order) if address == X["Bus Watchdog"])
    assert on < armed < goals[0] and goals[-1] < cleared


# -------------------------------------------------------- faults injected during playback
def play_with_faults(tmp_path: Path, *faults: str) -> tuple[mk.PlayReport, Path, Path]:
    """The tripod, forever, on an emulated chain whose faults begin 2 s into the motion (about two
    strides into the gait: the player's progress arms them, however long the start took on a
    loaded machine); bounded by a stop request 8 s into the motion should no fault come."""
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.emulator import Emulator

    trace, log = tmp_path / "trace.jsonl", tmp_path / "play.csv"
    motion = mk.load_motion(TRIPOD)
    stop = StopRequest()
    armed: list[float] = []
    with (
        Emulator(motion.robot.path, trace=trace, extra=[*faults, "--faults-from", "3600"]) as emu,
        DynamixelBus(motion.robot, emu.port) as bus,
        log.open("w", encoding="utf-8") as out,
    ):

        def progress(t: float, stats: object, worst: float) -> None:
            if t > 2.0 and not armed:
                emu.arm_faults()
                armed.append(t)
            if t > 8.0:
                stop("no fault came")

        report = play(motion, bus, rate_hz=100.0, loops=None, stop=stop, log=out, progress=progress)
    assert armed, "the faults were never armed"
    return report, trace, log


def goals_in(trace: Path) -> list[dict[str, int]]:
    return [r["values"] for r in goal_writes(trace)]  # type: ignore[misc]


@pytest.mark.realtime
def test_replies_lost_mid_gait_stop_the_chain_smoothly_and_say_so(tmp_path: Path) -> None:
    report, trace, log = play_with_faults(tmp_path, "--drop", "1.0")
    assert report.outcome == "fault", report.message
    assert "fast sync read failed after 3 attempt(s) over" in report.message
    assert "the rest of the chain was stopped smoothly" in report.message
    assert quantised_limits_hold(trace, log) > 100  # the stop that followed kept every limit


@pytest.mark.realtime
def test_a_servo_silenced_mid_gait_is_named_and_the_rest_stop_smoothly(tmp_path: Path) -> None:
    report, trace, log = play_with_faults(tmp_path, "--silence", "7")
    assert report.outcome == "fault", report.message
    joint = mk.load_motion(TRIPOD).robot.joints[6]
    assert joint.id == 7
    assert f"id 7 (joint {joint.name}): no answer to the fast sync read after 3 attempt(s)" in report.message
    assert quantised_limits_hold(trace, log) > 100


@pytest.mark.realtime
def test_an_overload_mid_gait_torques_that_servo_off_and_stops_the_others_smoothly(tmp_path: Path) -> None:
    report, trace, log = play_with_faults(tmp_path, "--hardware-error", "5:0x20@0")
    joint = mk.load_motion(TRIPOD).robot.joints[4]
    assert joint.id == 5
    assert report.outcome == "fault", report.message
    assert report.message.startswith(f"joint {joint.name}: overload error")
    assert "lighten it or lower the acceleration" in report.message
    records = [json.loads(line) for line in trace.read_text(encoding="utf-8").splitlines()]
    torque = [r["values"] for r in records if r.get("instruction") == "sync_write" and r.get("address") == 64]
    assert torque[0] == {str(j.id): 1 for j in mk.load_motion(TRIPOD).robot.joints}  # on at the start
    assert {"5": 0} in torque[1:]  # then that servo alone, off
    assert quantised_limits_hold(trace, log) > 100
    # the stop ends at rest: the last two goals are at most a tick apart
    before, last = goals_in(trace)[-2:]
    assert all(abs(before[i] - last[i]) <= 1 for i in last)


def play_with_a_stalled_emulator(
    tmp_path: Path, during_the_stop: bool, stall_s: float | None = None
) -> tuple[mk.PlayReport, Path, Path]:
    """The tripod on an emulated chain that is stopped (SIGSTOP) for ``stall_s`` (by default
    half as long again as the SDK waits for an answer): 1.5 s into the gait (which stops at
    3 s), or just after a stop was asked for 1.5 s in. Returns the report, the trace and the log."""
    import threading

    from dynamixel_sdk import port_handler

    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.emulator import Emulator

    trace, log = tmp_path / "trace.jsonl", tmp_path / "play.csv"
    motion = mk.load_motion(TRIPOD)
    stop = StopRequest()
    stall_s = stall_s or 1.5 * (2 * port_handler.LATENCY_TIMER + 2) / 1e3
    stalled: list[float] = []
    with (
        Emulator(motion.robot.path, trace=trace) as emu,
        DynamixelBus(motion.robot, emu.port) as bus,
        log.open("w", encoding="utf-8") as out,
    ):
        assert emu.process is not None
        pid = emu.process.pid

        def progress(t: float, stats: object, worst: float) -> None:
            if during_the_stop and t > 1.5 and not stop.requested:
                stop("mid-gait")
            elif not stalled and (stop.requested if during_the_stop else t > 1.5):
                stalled.append(t)
                os.kill(pid, signal.SIGSTOP)
                threading.Timer(stall_s, os.kill, (pid, signal.SIGCONT)).start()
            if t > 3.0:
                stop("the stall is over")

        report = play(motion, bus, rate_hz=100.0, loops=None, stop=stop, log=out, progress=progress)
    assert stalled
    return report, trace, log


@pytest.mark.realtime
def test_a_chain_that_stalls_past_the_timeout_mid_gait_is_waited_out_and_the_gait_goes_on(tmp_path: Path) -> None:
    """The emulator stopped (SIGSTOP) for longer than the SDK waits for an answer, as a machine
    that stalls a process stops it: its answers come late, all at once. The bus throws the late
    ones away instead of taking one for the answer to a later read, and the player carries on."""
    report, trace, log = play_with_a_stalled_emulator(tmp_path, during_the_stop=False)
    assert report.outcome == "stopped" and report.message == "the stall is over", report.message
    assert report.stats.missed >= 10  # the stall was real: a dozen deadlines and more went by
    assert quantised_limits_hold(trace, log) > 200  # and every goal on the wire kept the limits


def test_where_no_stop_fits_yet_the_motion_goes_on_until_one_does(monkeypatch: pytest.MonkeyPatch) -> None:
    """A state the move generator cannot stop within the limits (LimitError: moving fast close to
    a position limit) defers the stop by a cycle: the proven motion goes on, and the next cycle
    asks again."""
    from motionkit.moves import JointState, MoveGenerator

    asked: list[float] = []
    real_stop = MoveGenerator.stop

    def not_yet(self: MoveGenerator, start: JointState) -> mk.PiecewisePolynomial | None:
        asked.append(float(start.positions_rad[0]))
        if len(asked) <= 6:  # the first call is the warm-up before the loop
            raise mk.LimitError("not yet")
        return real_stop(self, start)

    monkeypatch.setattr(MoveGenerator, "stop", not_yet)
    _, report, t, goals, motion = run_on_model(loops=None, stop_at=1.0)
    assert report.outcome == "stopped", report.message
    assert len(asked) == 7 and len(set(asked[1:])) == 6  # asked again at each next cycle, the motion going on
    dt = np.diff(t)[:, None]
    v = np.diff(goals, axis=0) / dt
    assert np.all(np.abs(v) <= motion.limits.max_velocity_rad_s + 1e-6)
    assert np.abs(goals[-1] - goals[-2]).max() < 1e-6  # at rest at the end


@pytest.mark.realtime
def test_the_chain_gone_mid_gait_is_a_fault_report_not_a_crash(tmp_path: Path) -> None:
    """The emulator killed mid-gait, as a pulled USB adapter: every later call fails on the port
    itself; the player reports it (it cannot stop servos it can no longer reach)."""
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.emulator import Emulator

    motion = mk.load_motion(TRIPOD)
    stop = StopRequest()
    with Emulator(motion.robot.path) as emu, DynamixelBus(motion.robot, emu.port) as bus:

        def progress(t: float, stats: object, worst: float) -> None:
            if t > 1.0 and emu.process is not None and emu.process.poll() is None:
                emu.stop()
            if t > 8.0:
                stop("no fault came")

        report = play(motion, bus, rate_hz=100.0, loops=None, stop=stop, progress=progress)
    assert report.outcome == "fault", report.message
    assert "the port failed" in report.message and "is the adapter still connected" in report.message


def test_the_loop_runs_with_the_heap_frozen_and_gives_it_back() -> None:
    """Full collections would walk every object of the process (12-14 ms, three deadlines at
    200 Hz): during playback the objects alive before it are frozen out of them."""
    import gc

    frozen: list[int] = []
    cycles: list[float] = []

    def progress(t: float, stats: object, worst: float) -> None:
        cycles.append(t)
        if len(cycles) % 50 == 1:  # counting the frozen walks them all: a few times is enough
            frozen.append(gc.get_freeze_count())

    motion = mk.load_motion(TRIPOD)
    clock = FakeClock()
    with SimBus(motion.robot, clock=clock.now) as bus:
        report = play(motion, bus, clock=clock, progress=progress)
    assert report.outcome == "completed"
    assert frozen and min(frozen) > 10_000  # numpy, the profiles, the player...
    assert gc.get_freeze_count() == 0  # unfrozen after


@pytest.mark.realtime
def test_a_chain_stalled_past_the_bus_watchdog_ends_in_a_fault_that_says_so(tmp_path: Path) -> None:
    """The emulated chain stopped for 0.7 s mid-gait: the servos' Bus Watchdog (0.5 s) trips and
    they stand still, refusing goals, though every bus call is answered in the end. The player
    reads the watchdog back after the gap and ends with a fault that says so, not "completed"
    (nor a tracking fault that blames an overload)."""
    report, trace, log = play_with_a_stalled_emulator(tmp_path, during_the_stop=False, stall_s=0.7)
    assert report.outcome == "fault", report.message
    assert "bus watchdog tripped" in report.message, report.message
    assert quantised_limits_hold(trace, log) > 100


@pytest.mark.realtime
def test_with_the_sdks_default_timeout_a_short_stall_of_the_chain_is_survived(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The SDK's own 16 ms latency timer (it waits 34 ms for an answer) and the chain stopped
    for 0.3 s mid-gait, under the servos' watchdog: the reads keep trying until the chain
    answers (once three tries, 0.2 s, then a CommError), and the gait goes on."""
    from dynamixel_sdk import port_handler

    monkeypatch.setattr(port_handler, "LATENCY_TIMER", 16)
    monkeypatch.delenv("MOTIONKIT_LATENCY_TIMER_MS")
    report, trace, log = play_with_a_stalled_emulator(tmp_path, during_the_stop=False, stall_s=0.3)
    assert report.outcome == "stopped" and report.message == "the stall is over", report.message
    assert report.gaps >= 1
    assert quantised_limits_hold(trace, log) > 100


def small_sine(robot: mk.Robot) -> mk.JointCurve:
    """An 8 deg, 0.5 Hz sine on every joint about the emulator's start pose: a servo that stands
    still lags it by 8 deg at most, well inside the tracking tolerance (25 deg)."""
    amplitude, period = math.radians(8.0), 2.0
    limits = robot.limits()
    centre = np.clip(robot.neutral_rad, limits.min_rad + amplitude, limits.max_rad - amplitude)
    times = np.linspace(0.0, period, 17)[:-1]
    poses = centre + amplitude * np.sin(2 * np.pi * times / period)[:, None]
    return mk.JointCurve(mk.interpolate(times, poses, "natural", periodic=True, period_s=period), robot.names)


def play_small_sine(tmp_path: Path, *faults: str, arm_at_s: float | None = None) -> tuple[mk.PlayReport, Path, Path]:
    """The small sine twice on the emulated tripod chain, its faults begun ``arm_at_s`` into it."""
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.emulator import Emulator

    trace, log = tmp_path / "trace.jsonl", tmp_path / "play.csv"
    robot = mk.load_motion(TRIPOD).robot
    armed: list[float] = []
    with (
        Emulator(robot.path, trace=trace, extra=[*faults, "--faults-from", "3600"]) as emu,
        DynamixelBus(robot, emu.port) as bus,
        log.open("w", encoding="utf-8") as out,
    ):

        def progress(t: float, stats: object, worst: float) -> None:
            if arm_at_s is not None and t > arm_at_s and not armed:
                emu.arm_faults()
                armed.append(t)

        report = play(small_sine(robot), bus, rate_hz=100.0, loops=2, log=out, progress=progress)
    assert arm_at_s is None or armed, "the faults were never armed"
    return report, trace, log


@pytest.mark.realtime
def test_a_watchdog_tripped_without_a_gap_in_the_goals_is_noticed(tmp_path: Path) -> None:
    """Found as a HIL run that "completed" with every servo standing still: a servo whose bus
    watchdog trips though the host saw no gap (an adapter that held the goals back) answers every
    read, stands still and refuses goals. On a small motion it never lags by the tracking
    tolerance, so nothing read the watchdog back. Now a lag of a few degrees does (at most twice
    a second), and the play ends in a fault that names the servo."""
    report, trace, log = play_small_sine(tmp_path, "--watchdog-trip", "5@0", arm_at_s=1.0)
    joint = mk.load_motion(TRIPOD).robot.joints[4]
    assert joint.id == 5
    assert report.outcome == "fault", report.message
    assert f"bus watchdog tripped ({joint.name})" in report.message, report.message
    assert quantised_limits_hold(trace, log) > 50


@pytest.mark.realtime
def test_a_stall_between_arming_the_watchdog_and_the_first_goal_is_noticed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The other way to that HIL run: the host stalls after the watchdog is armed and before the
    first goal (it was armed before the loop's first full collection, which on a loaded machine
    took long), so every servo's watchdog trips before playback begins, and the loop, which counted
    gaps from its first goal on, never looked. Now it arms as it starts, and the silence since the
    arming counts as a gap would."""
    from motionkit.bus.dynamixel import DynamixelBus

    arm = DynamixelBus.arm_watchdog

    def arm_then_stall(self: DynamixelBus, seconds: float | None) -> None:
        arm(self, seconds)
        if seconds is not None:
            time.sleep(0.7)  # the host stalls, past the watchdog's 0.5 s

    monkeypatch.setattr(DynamixelBus, "arm_watchdog", arm_then_stall)
    report, trace, log = play_small_sine(tmp_path)
    assert report.outcome == "fault", report.message
    assert "bus watchdog tripped (" in report.message, report.message
    assert report.max_tracking_rad.max() < math.radians(25.0)  # no tracking fault could have said it
    assert quantised_limits_hold(trace, log) >= 1  # what was sent (refused or not) kept the limits


def test_a_watchdog_read_back_after_a_gap_ends_a_looping_motion() -> None:
    """Found hanging in CI on a loaded machine: a stall short of the watchdog by the host's own
    reckoning (the bus calls were answered), so the looping gait was rejoined; then the watchdog
    read back tripped. The session faulted and was 'stopping', but its timeline was the endless
    loop, so playback never ended. Now the goals stand at the last one, and the session ends."""
    from motionkit.moves import JointState, MoveGenerator
    from motionkit.timeline import Timeline

    motion = mk.load_motion(TRIPOD)
    limits = motion.limits
    start = JointState.of(motion.curve(), motion.curve().start_s)
    timeline = Timeline(MoveGenerator(limits), start)
    timeline.command(0.0, timeline.into_motion(start, motion.curve(), None, 0.0, owner=1))
    assert math.isinf(timeline.end_s)  # a loop played until stopped
    session = Session(timeline, limits, StopRequest(), math.radians(25.0), 0.25)
    t = 0.0
    for _ in range(150):  # 1.5 s of the gait at 100 Hz
        session.goal(t)
        session.last_t = session.last_sent = session.last_bus = t
        t += 0.01
    t += 0.3  # a gap the watchdog (0.5 s) would not see out by the host's clock
    session.rejoin(t, 0.5)
    assert session.outcome != "fault"  # rejoined: the gait goes on
    session.tripped = lambda: (0, 3)  # but read back, two servos' watchdog tripped
    assert session.watchdog_tripped()
    assert session.outcome == "fault" and "bus watchdog tripped" in session.message
    for k in range(10):
        _, done = session.goal(t + 0.01 * k)
        if done:
            break
    assert done, "the session ends, at the last goal"
