"""``motionkit bench play``: the player's tick lateness, missed deadlines and highest rate,
on the clock alone, the servo model and the emulated chain; and on two buses against one.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from motionkit.bench.bus import SplitRow, layout_name, split_buses
from motionkit.bench.engine import best_of
from motionkit.bench.machine import cpu_jiffies, stolen_since
from motionkit.bench.report import percent, table, verdict
from motionkit.bench.wire import LoopbackPort
from motionkit.bus.base import ServoBus
from motionkit.bus.dynamixel.protocol import read_every_for
from motionkit.errors import BenchError
from motionkit.profiles.robot import Robot
from motionkit.scheduler import LoopStats, MonotonicClock, Schedule, quiet_collector

if TYPE_CHECKING:
    from motionkit.profiles import AnyMotion


def split_play_rows(motion: AnyMotion, split: Robot, seconds: float = 3.0, emulated: bool = True) -> list[SplitRow]:
    """The player's highest cycle rate, flat out (asked for more than any bus keeps, reading
    every cycle: the median cycle), on the motion's robot (one bus) and on ``split`` (its
    servos on several buses): on the wire model and (``emulated``) on emulated chains."""
    rows = []
    lines = ("wire model", "emulated chains") if emulated else ("wire model",)
    for line in lines:
        for layout, which in ((f"1 bus of {len(motion.robot.joints)}", motion.robot), (layout_name(split), split)):
            ticks: list[float] = []
            with split_buses(which, line) as bus:
                play_for(bus, motion, line, 5000.0, seconds, 1, ticks, tracking=line != "wire model")
            cycle = float(np.median(np.diff(ticks))) if len(ticks) > 2 else math.nan
            rows.append(SplitRow(line, layout, 1 / cycle))
    return rows


def host_cycle_us(robot_path: str, cycles: int = 2000) -> float:
    """The host's own time for one write_goals + read_state, the port answering instantly."""
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.profiles import load_robot

    robot = load_robot(robot_path)
    goals = np.zeros(len(robot.joints))
    with DynamixelBus(robot, "loopback", port_factory=lambda _name: LoopbackPort(robot_path)) as bus:

        def cycle() -> None:
            for _ in range(cycles):
                bus.write_goals(goals)
                bus.read_state()

        return best_of(cycle, 3) / cycles * 1e6


@dataclass(frozen=True)
class PlayRow:
    """One run of the player at one rate: its tick lateness, deadlines missed and the CPU time stolen."""

    bus: str
    rate_hz: float
    read_every: int
    seconds: float
    achieved_hz: float
    p50_ms: float
    p99_ms: float
    max_ms: float
    missed: int
    cycles: int
    skips: int
    # the share of CPU time the hypervisor kept from this machine during the run (nan: unknown);
    # a stall it causes is the machine's, and the clock alone sees it too
    stolen: float = math.nan


def _row(
    name: str, rate: float, every: int, seconds: float, stats: LoopStats, start: tuple[int, int] | None
) -> PlayRow:
    return PlayRow(
        name,
        rate,
        every,
        seconds,
        stats.achieved_rate_hz,
        stats.jitter_s(50) * 1e3,
        stats.jitter_s(99) * 1e3,
        (stats.lateness.max_s if stats.cycles else math.nan) * 1e3,
        stats.missed,
        stats.cycles,
        stats.skip_count,
        stolen_since(start),
    )


def clock_alone(rate_hz: float, seconds: float) -> PlayRow:
    """The reference: the same schedule on the same clock doing nothing at all. Its lateness is
    the machine's own (the OS waking the process late, a virtual CPU descheduled), a floor no
    loop on this machine can go below."""
    start = cpu_jiffies()
    with quiet_collector():  # as the player does
        schedule = Schedule(MonotonicClock(), rate_hz)
        while schedule.k < rate_hz * seconds:
            schedule.next()
    return _row("clock alone (floor)", rate_hz, 0, seconds, schedule.stats, start)


def play_for(
    bus: ServoBus,
    motion: AnyMotion,
    name: str,
    rate: float,
    seconds: float,
    every: int,
    ticks: list[float] | None = None,
    tracking: bool = True,
) -> PlayRow:
    """The player for ``seconds`` of the motion; ``ticks`` gets the clock at the end of each
    cycle. Without ``tracking`` the player does not judge how the servos follow (on the wire
    model they stand still)."""
    from motionkit.player import TRACKING_TOLERANCE_RAD, StopRequest, play

    stop = StopRequest()

    def progress(t: float, stats: LoopStats, worst: float) -> None:
        if ticks is not None:
            ticks.append(time.monotonic())
        if t >= seconds and not stop.requested:
            stop("benchmark over")

    start = cpu_jiffies()
    report = play(
        motion,
        bus,
        rate_hz=rate,
        loops=None,
        stop=stop,
        progress=progress,
        read_every=every,
        overload_fault=False,
        tracking_tolerance_rad=TRACKING_TOLERANCE_RAD if tracking else math.inf,
    )
    if report.outcome != "stopped":  # a run that faulted measured something else
        raise BenchError(f"{name} at {rate:g} Hz: {report.outcome}: {report.message}")
    return _row(name, rate, every, seconds, report.stats, start)


@contextmanager
def emulated_chain(motion: AnyMotion) -> Iterator[ServoBus]:
    """The motion's robot on an emulated chain, through the SDK, open for several runs."""
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.emulator import Emulator

    with Emulator(motion.robot.path) as emu, DynamixelBus(motion.robot, emu.port) as bus:
        yield bus


def emulated_row(
    motion: AnyMotion,
    rate: float,
    seconds: float,
    every: int | None = None,
    ticks: list[float] | None = None,
    chain: ServoBus | None = None,
) -> PlayRow:
    """The player on the emulated chain (``chain``, or one of its own), through the SDK; reading
    every ``every``-th cycle (default: as :func:`read_every_for` chooses, as ``motionkit play``
    does)."""
    if chain is None:
        with emulated_chain(motion) as own:
            return emulated_row(motion, rate, seconds, every, ticks, own)
    k = every or read_every_for(len(motion.joints), motion.robot.baud, rate, motion.robot.protocol)
    return play_for(chain, motion, "emulated chain", rate, seconds, k, ticks)


def flat_out_cycle_s(motion: AnyMotion, ceiling_hz: float, seconds: float, chain: ServoBus | None = None) -> float:
    """The player's cycle when asked for twice the bus's ceiling (so each cycle starts as soon as
    the last one's answer is in), reading every cycle: the median time from one cycle's end to the
    next's. The median leaves out the machine's stalls, which the no-miss search cannot."""
    ticks: list[float] = []
    emulated_row(motion, 2 * ceiling_hz, seconds, every=1, ticks=ticks, chain=chain)
    return float(np.median(np.diff(ticks))) if len(ticks) > 2 else math.nan


def play_rows(motion: AnyMotion, rates: tuple[float, ...], seconds: float) -> list[PlayRow]:
    """At each rate: the clock alone (the reference), the player on the emulated chain through
    the SDK, and on SimBus in real time; tick lateness against the deadlines."""
    from motionkit.bus.sim import SimBus

    rows = []
    for rate in rates:
        rows.append(clock_alone(rate, seconds))
        rows.append(emulated_row(motion, rate, seconds))
        with SimBus(motion.robot, clock=time.monotonic) as sim:
            rows.append(play_for(sim, motion, "SimBus (real time)", rate, seconds, 1))
    return rows


def sustained_rate(
    motion: AnyMotion,
    ceiling_hz: float,
    seconds: float = 5.0,
    chain: ServoBus | None = None,
    flat_out_hz: float = math.inf,
) -> list[PlayRow]:
    """The highest rate the player keeps on the emulated chain with no missed deadline, reading
    every cycle (so the bus's ceiling is one write and one position read per period): bisection
    between 100 Hz and the lower of the ceiling and ``flat_out_hz`` (the rate of the median cycle
    flat out: a shorter period is overrun by most cycles, so it misses), to 2 % of the ceiling.
    A rate is kept when one of two trials misses nothing: a machine that stalls now and then (the
    clock alone shows how often) can spoil one trial, but a rate out of reach fails both. All
    trials on one chain (``chain``, or one of its own). Returns every trial, in the order run."""
    if chain is None:
        with emulated_chain(motion) as own:
            return sustained_rate(motion, ceiling_hz, seconds, own, flat_out_hz)
    trials: list[PlayRow] = []
    low, high = 100.0, min(ceiling_hz, flat_out_hz) if flat_out_hz > 100.0 else ceiling_hz
    while high - low > 0.02 * ceiling_hz:
        middle = round(0.5 * (low + high))
        trials.append(emulated_row(motion, middle, seconds, every=1, chain=chain))
        if trials[-1].missed:
            trials.append(emulated_row(motion, middle, seconds, every=1, chain=chain))
        low, high = (middle, high) if trials[-1].missed == 0 else (low, middle)
    return trials


def render_play(rows: list[PlayRow]) -> str:
    """A plain-text table of the player rows."""
    head = (
        "loop",
        "rate",
        "read",
        "s",
        "achieved",
        "p50 ms",
        "p99 ms",
        "max ms",
        "missed",
        "skips",
        "cycles",
        "stolen",
    )
    cells = [
        (
            r.bus,
            f"{r.rate_hz:.0f}",
            f"1/{r.read_every}" if r.read_every else "-",
            f"{r.seconds:.0f}",
            f"{r.achieved_hz:.1f}",
            f"{r.p50_ms:.3f}",
            f"{r.p99_ms:.3f}",
            f"{r.max_ms:.3f}",
            r.missed,
            r.skips,
            r.cycles,
            percent(r.stolen),
        )
        for r in rows
    ]
    return table(head, cells)


def render_flat_out(cycle_s: float, ceiling_hz: float) -> str:
    """One line: the player's median cycle when asked for twice the ceiling, beside the wire's cycle."""
    return (
        f"flat out (asked {2 * ceiling_hz:.0f} Hz, reading every cycle): median cycle {cycle_s * 1e3:.3f} ms, "
        f"{1 / cycle_s:.0f} cycles/s, {1 / (cycle_s * ceiling_hz):.0%} of the ceiling; the cycle on the wire alone "
        f"is {1e3 / ceiling_hz:.3f} ms"
    )


def target_met(run: PlayRow) -> bool:
    """The 200 Hz target: no missed deadline, p99 lateness at most 0.3 ms."""
    return run.missed == 0 and run.p99_ms <= 0.3


def render_target(floor: PlayRow, run: PlayRow) -> str:
    """The 200 Hz target run's verdict, beside the clock alone run just before it."""
    return (
        f"200 Hz on the emulated chain for {run.seconds:g} s: {run.missed} missed, p99 {run.p99_ms:.3f} ms "
        f"(target 0 missed and p99 <= 0.3 ms: {verdict(target_met(run))}); the clock alone: "
        f"{floor.missed} missed, p99 {floor.p99_ms:.3f} ms; CPU time stolen during the run: {percent(run.stolen)}"
    )


def sustained_met(trials: list[PlayRow], ceiling_hz: float) -> bool:
    """The highest rate kept is at least 90 % of the bus's ceiling."""
    return any(t.missed == 0 and t.rate_hz >= 0.9 * ceiling_hz for t in trials)


def render_sustained(trials: list[PlayRow], ceiling_hz: float) -> str:
    """One line: the highest rate kept with no missed deadline, and every rate tried."""
    kept = [t.rate_hz for t in trials if t.missed == 0]
    best = f"{max(kept):.0f} Hz ({max(kept) / ceiling_hz:.0%})" if kept else "none"
    tried = ", ".join(f"{t.rate_hz:.0f} Hz: {t.missed} missed (stolen {percent(t.stolen)})" for t in trials)
    outcome = verdict(sustained_met(trials, ceiling_hz))
    return (
        f"highest rate kept with no missed deadline, reading every cycle: {best} of the bus's ceiling "
        f"{ceiling_hz:.0f} Hz (target >= 90 %: {outcome})\n(trials of {trials[0].seconds:g} s, a second "
        f"one where the first missed: {tried})"
    )
