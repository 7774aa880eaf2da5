"""``motionkit bench live``: the live robot's loop while the script is busy, beside it idle.

A script drives the hexapod's tripod gait at 200 Hz on the emulated chain through
:func:`motionkit.connect`; in one run its own thread then sleeps, in the other it spins pure
Python (holding the interpreter's lock all the while) for the same time. The loop runs in a
process of its own, so the two should not differ beyond the machine's noise; a loop in a thread
of the script would lose its deadlines to the spinning thread.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from motionkit.bench.machine import cpu_jiffies, stolen_since
from motionkit.bench.report import table
from motionkit.files import shipped
from motionkit.player import PlayReport

if TYPE_CHECKING:
    from motionkit.curve import FloatArray
    from motionkit.live import LiveRobot
    from motionkit.profiles.robot import Robot

TRIPOD = shipped("hexapod/tripod.toml")


@dataclass(frozen=True)
class LiveRow:
    """One run of the live robot's loop (or the in-thread reference): cycles, misses, tick lateness, gaps."""

    script: str
    rate_hz: float
    cycles: int
    missed: int
    p50_s: float
    p99_s: float
    max_s: float
    gaps: int
    stolen: float  # the share of CPU time the hypervisor kept (Linux steal time), or NaN
    work_p50_s: float = float("nan")  # the cycle's own work, from its start to its sleep
    work_p99_s: float = float("nan")
    work_max_s: float = float("nan")


def _spin(until: float) -> None:
    """Pure Python work until ``until``: the interpreter's lock is hardly ever free."""
    n = 0
    while time.monotonic() < until:
        n += sum(range(1000))


def _command(robot: LiveRobot, until: float) -> None:
    """A script that sends 1,000 commands a second until ``until``: new targets near where the
    legs stand, and every 50th a burst of ten timed gotos, queued (each planned with its ease)."""
    k = 0
    while time.monotonic() < until:
        k += 1
        sway = 5.0 * math.sin(k / 200.0)
        if k % 50 == 0:
            for n in range(10):
                robot.goto(pose_deg={robot.names[0]: sway + n}, duration_s=0.05, queue=True)
        else:
            robot.set_target(pose_deg={robot.names[0]: sway})
        time.sleep(0.001)


def live_row(motion: Path, busy: bool | str, seconds: float, rate_hz: float = 200.0) -> LiveRow:
    """The tripod for ``seconds`` on the emulated chain, the script's thread busy, idle, or
    (``busy="commands"``) sending 1,000 commands a second."""
    from motionkit.live import connect
    from motionkit.profiles import load_motion

    loaded = load_motion(motion)
    with connect(loaded.robot, rate_hz=rate_hz) as robot:
        robot.play(loaded, loops=None)
        time.sleep(1.0)  # the blend in and the first stride: not measured apart
        start = cpu_jiffies()
        until = time.monotonic() + seconds
        if busy == "commands":
            _command(robot, until)
        else:
            worker = threading.Thread(target=_spin if busy else time.sleep, args=(until if busy else seconds,))
            worker.start()
            worker.join()
        stolen = stolen_since(start)
    name = {"commands": "live, 1000 commands/s", True: "live, script busy", False: "live, script idle"}[busy]
    return _row(name, robot.report, stolen)


def in_thread_row(motion: Path, seconds: float, rate_hz: float = 200.0) -> LiveRow:
    """The reference: the same player in a thread of the script, on the same emulated chain,
    while the script's other thread spins as above (the design the live robot does not use)."""
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.emulator import Emulator
    from motionkit.player import StopRequest, play
    from motionkit.profiles import load_motion

    loaded = load_motion(motion)
    stop = StopRequest()
    reports: list[PlayReport] = []
    with Emulator(loaded.robot.path) as emu, DynamixelBus(loaded.robot, emu.port) as bus:
        player = threading.Thread(
            target=lambda: reports.append(
                play(loaded, bus, rate_hz=rate_hz, loops=None, stop=stop, overload_fault=False)
            )
        )
        player.start()
        time.sleep(1.0)
        start = cpu_jiffies()
        _spin(time.monotonic() + seconds)
        stolen = stolen_since(start)
        stop("benchmark over")
        player.join()
    return _row("in a thread, script busy", reports[0], stolen)


def _row(name: str, report: PlayReport, stolen: float) -> LiveRow:
    stats = report.stats
    lateness = (stats.jitter_s(50), stats.jitter_s(99), stats.lateness.max_s)
    work = (stats.work.percentile(50), stats.work.percentile(99), stats.work.max_s)
    return LiveRow(name, stats.rate_hz, stats.cycles, stats.missed, *lateness, report.gaps, stolen, *work)


def render_live(rows: list[LiveRow]) -> str:
    """A plain-text table of the live rows: lateness, gaps and the loop's own work per cycle."""
    head = (
        "loop",
        "rate",
        "cycles",
        "missed",
        "p50",
        "p99",
        "max",
        "gaps",
        "stolen",
        "work p50",
        "work p99",
        "work max",
    )

    def ms(seconds: float) -> str:
        return f"{seconds * 1e3:.3f}ms"

    cells = [
        (
            r.script,
            f"{r.rate_hz:.0f}Hz",
            r.cycles,
            r.missed,
            ms(r.p50_s),
            ms(r.p99_s),
            ms(r.max_s),
            r.gaps,
            f"{r.stolen:.1%}",
            ms(r.work_p50_s),
            ms(r.work_p99_s),
            ms(r.work_max_s),
        )
        for r in rows
    ]
    return table(head, cells)


# ------------------------------------------------------------------------- scenarios
PAN_TILT = shipped("pan-tilt/robot.toml")


@dataclass(frozen=True)
class ScenarioRow:
    """One fault-injection scenario on the emulated pan-tilt: how it ended, how late the timed
    move ended against its own duration, the worst acceleration its goals imply (between gaps, by
    their planned times) as a share of the limit, the gaps, and the cycle's own work."""

    scenario: str
    outcome: str
    late_s: float
    worst_acceleration: float
    gaps: int
    work_p99_s: float
    work_max_s: float
    behind_p50_deg: float = math.nan  # a stream's: how far the commanded pose trails the target
    behind_max_deg: float = math.nan


def _worst_acceleration(log: Path, robot: Robot, gap_s: float) -> float:
    """The largest |second difference| of the logged goals over the limit, by planned times,
    leaving out the triples that span a gap (the servos stood still there), less what the log's
    rounding of angles and times can make of it. A second divided difference of a C2 curve is
    its acceleration somewhere between, so above the limit only where the goals broke it."""
    rows = [r.split(",") for r in log.read_text(encoding="utf-8").splitlines() if r and not r.startswith("#")][1:]
    n = len(robot.joints)
    data = np.array([[float(r[-1]), *(float(v) for v in r[3 : 3 + n])] for r in rows if len(r) == 4 + 2 * n])
    t, q = data[:, 0], np.radians(data[:, 1:])
    dt = np.diff(t)
    v = np.diff(q, axis=0) / dt[:, None]
    a = 2 * np.diff(v, axis=0) / (t[2:] - t[:-2])[:, None]
    steady = (dt[:-1] <= gap_s) & (dt[1:] <= gap_s)
    rounding = math.radians(0.5e-4)  # the log writes degrees to 4 decimals: the goals are off by that
    late = 0.5e-6  # and times to 6: a goal moving at v is off by v * 0.5 us in time
    speed = np.maximum(np.abs(v[:-1]), np.abs(v[1:]))[steady]
    limit = robot.limits().max_acceleration_rad_s2
    short = dt[:-1][steady, None] ** 2  # the difference divides by it: a short cycle magnifies rounding
    excess = (np.abs(a[steady]) - 4 * rounding / short - 4 * speed * late / short) / limit
    return float(max(excess.max(initial=0.0), 0.0))


def scenario_rows(rate_hz: float = 100.0) -> list[ScenarioRow]:
    """The scenarios of issue 21, each on a fresh emulated pan-tilt: a timed move replaced while
    fast, a burst of 100 commands behind a fast timed move, the loop stopped 0.3 s mid-move (a
    stall), and the loop held up 25 ms of every 35 ms (a choke)."""
    import os
    import signal
    import tempfile

    from motionkit.errors import MotionkitError
    from motionkit.live import connect
    from motionkit.profiles import load_robot

    robot = load_robot(PAN_TILT)
    rows = []
    for scenario in ("replace while fast", "burst of 100 commands", "stall 0.3 s", "choke 25 of 35 ms"):
        with tempfile.TemporaryDirectory() as folder:
            log = Path(folder) / "live.csv"
            outcome, late = "completed", math.nan
            with connect(robot, rate_hz=rate_hz, log=log) as head:
                pid = head._process.pid
                move = head.goto(pose_deg={"pan": 80.0}, duration_s=2.0, ease="linear")
                time.sleep(0.8)
                began = time.monotonic()
                try:
                    if scenario == "replace while fast":
                        move = head.goto(pose_deg={"pan": -60.0, "tilt": 20.0}, duration_s=1.5)
                    elif scenario == "burst of 100 commands":
                        for k in range(100):
                            head.goto(pose_deg={"tilt": float(k % 20)}, duration_s=0.05, queue=True)
                    elif scenario == "stall 0.3 s":
                        os.kill(pid, signal.SIGSTOP)
                        time.sleep(0.3)
                        os.kill(pid, signal.SIGCONT)
                    else:
                        _choke(pid, until=time.monotonic() + 12.0, done=move)
                    report = move.wait(15.0)
                    outcome = str(report.outcome)
                    asked = 2.0 - 0.8 if scenario != "replace while fast" else 1.5
                    late = (time.monotonic() - began) - asked if scenario != "burst of 100 commands" else math.nan
                except (MotionkitError, TimeoutError) as err:
                    outcome = f"{type(err).__name__}: {str(err)[:60]}"
            stats = head.report.stats
            gap_s = max(2.0 / rate_hz, 0.010)
            worst = _worst_acceleration(log, robot, gap_s)
            rows.append(
                ScenarioRow(
                    scenario, outcome, late, worst, head.report.gaps, stats.work.percentile(99), stats.work.max_s
                )
            )
    rows += [tracker_row(rate_hz, stalls=0), tracker_row(rate_hz), puppet_row(rate_hz, stalls=0), puppet_row(rate_hz)]
    return rows


TRACKER_STALLS = 20


def _stall_times(rng: np.random.Generator, stalls: int) -> tuple[FloatArray, FloatArray]:
    """When (seconds from the start) and for how long the loop's process is stopped: ``stalls``
    stops of 20-300 ms, one after another 0.1-0.6 s apart, from 1 s in (back to back, two would
    be one past the bus watchdog)."""
    lengths = rng.uniform(0.02, 0.3, stalls)
    starts = 1.0 + np.cumsum(rng.uniform(0.1, 0.6, stalls)) + np.concatenate([[0.0], np.cumsum(lengths[:-1])])
    return starts, lengths


def _stream_setup(
    seed: int, stalls: int, seconds: float
) -> tuple[Robot, Callable[[float], FloatArray], FloatArray, FloatArray, float]:
    """A stream's scenario on the pan-tilt: the robot, the point it follows (seconds -> pan and
    tilt, rad: moving at half the velocity limit, past the range part of the time), the stalls
    (:func:`_stall_times`) and how long it runs (past the last stall)."""
    from motionkit.profiles import load_robot

    robot = load_robot(PAN_TILT)
    limits = robot.limits()
    amplitude = 1.3 * limits.max_rad
    omega = 0.5 * limits.max_velocity_rad_s / amplitude
    starts, lengths = _stall_times(np.random.default_rng(seed), stalls)
    seconds = max(seconds, float(starts[-1] + lengths[-1]) + 1.0) if stalls else seconds

    def point(t_s: float) -> FloatArray:
        return np.asarray(amplitude * np.sin(omega * t_s + np.array([0.0, 1.0])), dtype=np.float64)

    return robot, point, starts, lengths, seconds


def _stop_at(pid: int, began: float, starts: FloatArray, lengths: FloatArray) -> threading.Thread:
    """A thread that stops process ``pid`` at each of ``starts`` (seconds after ``began``, the
    monotonic clock) for ``lengths``; started."""
    import os
    import signal

    def stall() -> None:
        for at, length in zip(starts, lengths, strict=True):
            time.sleep(max(0.0, began + at - time.monotonic()))
            os.kill(pid, signal.SIGSTOP)
            time.sleep(length)
            os.kill(pid, signal.SIGCONT)

    stopper = threading.Thread(target=stall, daemon=True)
    stopper.start()
    return stopper


def _stream_row(
    name: str, head: LiveRobot, log: Path, outcome: str, behind: list[float], rate_hz: float
) -> ScenarioRow:
    robot = head.robot
    stats = head.report.stats
    worst = _worst_acceleration(log, robot, max(2.0 / rate_hz, 0.010))
    if outcome == "completed" and head.report.outcome == "fault":
        outcome = f"fault: {head.report.message[:60]}"
    return ScenarioRow(
        name,
        outcome,
        math.nan,
        worst,
        head.report.gaps,
        stats.work.percentile(99),
        stats.work.max_s,
        float(np.median(behind)) if behind else math.nan,
        max(behind, default=math.nan),
    )


def tracker_row(
    rate_hz: float = 100.0, seconds: float = 12.0, seed: int = 33, stalls: int = TRACKER_STALLS
) -> ScenarioRow:
    """A tracker through stalls, on a fresh emulated pan-tilt: ``set_target`` at 60 Hz after a
    point moving at half the velocity limit (held at the range's edge part of the time, as a
    puppet's leader past the follower's range is), while the loop's process is stopped
    ``stalls`` times (:func:`_stall_times`; none: the reference), for ``seconds`` at least;
    how far the commanded pose trails the target (the worst: right after a stall), and whether
    it ended without a fault."""
    import tempfile

    from motionkit.errors import MotionkitError
    from motionkit.live import connect

    robot, point, starts, lengths, seconds = _stream_setup(seed, stalls, seconds)
    limits = robot.limits()
    behind: list[float] = []
    outcome = "completed"
    with tempfile.TemporaryDirectory() as folder:
        log = Path(folder) / "live.csv"
        with connect(robot, rate_hz=rate_hz, log=log) as head:
            began = time.monotonic()
            stopper = _stop_at(head._process.pid, began, starts, lengths)
            try:
                while (now := time.monotonic() - began) < seconds:
                    target = np.clip(point(now), limits.min_rad, limits.max_rad)
                    head.set_target(target)
                    behind.append(float(np.degrees(np.abs(target - head.state().positions_rad).max())))
                    time.sleep(1.0 / 60.0)
            except MotionkitError as err:
                outcome = f"{type(err).__name__}: {str(err)[:60]}"
            stopper.join()
        return _stream_row(
            f"tracker, {stalls} stalls" if stalls else "tracker, no stall", head, log, outcome, behind, rate_hz
        )


def puppet_row(
    rate_hz: float = 100.0, seconds: float = 12.0, seed: int = 34, stalls: int = TRACKER_STALLS
) -> ScenarioRow:
    """A puppet session through stalls: an emulated pan-tilt leader, limp, moved by a hand
    (a thread posing it at 30 Hz along a point moving at half the follower's velocity limit,
    past its range part of the time) drives a fresh emulated pan-tilt follower through
    :func:`motionkit.puppet.puppeteer` at 50 Hz, while the follower's loop process is stopped
    ``stalls`` times (:func:`_stall_times`); how far the follower's commanded pose trails the
    leader's (held inside its range), and whether it ended without a fault."""
    import tempfile

    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.emulator import Emulator
    from motionkit.live import connect
    from motionkit.puppet import puppeteer

    robot, point, starts, lengths, seconds = _stream_setup(seed, stalls, seconds)
    behind: list[float] = []
    ids = [j.id for j in robot.joints]
    with (
        tempfile.TemporaryDirectory() as folder,
        Emulator(PAN_TILT) as leader,
        DynamixelBus(robot, leader.port) as leader_bus,
    ):
        log = Path(folder) / "live.csv"
        with connect(robot, rate_hz=rate_hz, log=log) as follower:
            began = time.monotonic()
            done = threading.Event()

            def hand() -> None:
                while not done.is_set():
                    now = time.monotonic() - began
                    pose = np.degrees(point(now))
                    leader.move_by_hand(dict(zip(ids, pose.tolist(), strict=True)))
                    time.sleep(1.0 / 30.0)

            hands = threading.Thread(target=hand, daemon=True)
            leader_bus.torque(False)
            hands.start()
            stopper = _stop_at(follower._process.pid, began, starts, lengths)
            report = puppeteer(
                leader_bus,
                robot,
                follower,
                rate_hz=50.0,
                duration_s=seconds,
                progress=lambda _t, held, commanded: behind.append(float(np.degrees(np.abs(held - commanded).max()))),
            )
            done.set()
            stopper.join()
            hands.join()
        outcome = "completed" if report.ok else f"{report.outcome}: {report.message[:60]}"
        return _stream_row(
            f"puppet, {stalls} stalls" if stalls else "puppet, no stall", follower, log, outcome, behind, rate_hz
        )


def _choke(pid: int, until: float, done: Any) -> None:
    """Hold process ``pid`` stopped 25 ms of every 35 ms until ``until`` or ``done`` is done."""
    import os
    import signal

    while time.monotonic() < until:
        os.kill(pid, signal.SIGSTOP)
        time.sleep(0.025)
        os.kill(pid, signal.SIGCONT)
        time.sleep(0.010)
        try:
            if done.done:
                return
        except Exception:  # the fault that ends it: the caller's wait() raises it
            return


def render_scenarios(rows: list[ScenarioRow]) -> str:
    """A plain-text table of the fault scenarios: how each ended, how late, the worst acceleration."""
    head = ("scenario", "outcome", "late", "worst a", "gaps", "work p99", "work max", "behind p50/max")
    cells = [
        (
            r.scenario,
            r.outcome[:40],
            "-" if math.isnan(r.late_s) else f"{r.late_s:+.3f}s",
            f"{r.worst_acceleration:.0%}",
            r.gaps,
            f"{r.work_p99_s * 1e3:.3f}ms",
            f"{r.work_max_s * 1e3:.3f}ms",
            "-" if math.isnan(r.behind_max_deg) else f"{r.behind_p50_deg:.1f}/{r.behind_max_deg:.1f}deg",
        )
        for r in rows
    ]
    return table(head, cells, align="ll")


# ------------------------------------------------------------------------------ soak
@dataclass(frozen=True)
class SoakRow:
    """A long run's memory: the loop process's and the script's resident size at the end, and
    each one's slope over the run's second half, MB an hour (target: at most 1)."""

    seconds: float
    loop_mb: float
    script_mb: float
    loop_mb_per_hour: float
    script_mb_per_hour: float


def _rss_mb(pid: int) -> float:
    """A process's resident set size, MB (Linux: /proc/PID/status)."""
    with open(f"/proc/{pid}/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return math.nan


def soak_row(seconds: float, rate_hz: float = 200.0) -> SoakRow:
    """The tripod forever on the emulated hexapod for ``seconds``, the script sending a target
    every 20 ms to the first coxa beside it (so moves are planned all the while); RSS sampled
    each second (eight times in all in a soak shorter than 8 s)."""
    import os

    from motionkit.live import connect
    from motionkit.profiles import load_motion

    loaded = load_motion(TRIPOD)
    samples: list[tuple[float, float, float]] = []
    with connect(loaded.robot, rate_hz=rate_hz) as robot:
        robot.play(loaded, loops=None)
        began = time.monotonic()
        next_sample = began
        k = 0
        while (now := time.monotonic()) - began < seconds:
            if now >= next_sample:
                samples.append((now - began, _rss_mb(robot._process.pid), _rss_mb(os.getpid())))
                next_sample += min(1.0, seconds / 8)
            if k % 250 == 249:  # every 5 s the gait again, blended in
                robot.play(loaded, loops=None)
            else:
                robot.set_target(pose_deg={robot.names[0]: 5.0 * math.sin(k / 50.0)})
            k += 1
            time.sleep(0.02)
    t, loop_mb, script_mb = (np.array(column) for column in zip(*samples, strict=True))
    half = t >= t[-1] / 2

    def slope(values: FloatArray) -> float:
        return float(np.polyfit(t[half], values[half], 1)[0] * 3600.0) if half.sum() >= 2 else math.nan

    return SoakRow(float(t[-1]), float(loop_mb[-1]), float(script_mb[-1]), slope(loop_mb), slope(script_mb))


__all__ = [
    "LiveRow",
    "ScenarioRow",
    "SoakRow",
    "live_row",
    "render_live",
    "render_scenarios",
    "scenario_rows",
    "soak_row",
]
