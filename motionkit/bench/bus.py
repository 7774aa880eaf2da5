"""``motionkit bench bus``: cycles a second against the emulated chain beside the wire's
ceiling, and the same servos on two buses against one.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from motionkit.bench.report import table
from motionkit.bench.wire import WirePort
from motionkit.bus.base import PipelinedBus
from motionkit.bus.dynamixel.protocol import ceiling_s
from motionkit.profiles.robot import Robot

if TYPE_CHECKING:
    pass


# ------------------------------------------------------------------------------- the bus
@dataclass(frozen=True)
class BusRow:
    """Cycles per second of one workload at one baud rate, beside the wire's ceiling."""

    baud: int
    workload: str
    cycles_per_s: float
    ceiling_per_s: float
    host_overhead_us: float

    @property
    def fraction(self) -> float:
        """The share of the ceiling reached (1.0: as fast as the wire)."""
        return self.cycles_per_s / self.ceiling_per_s


def bus_rows(robot_path: str, bauds: tuple[int, ...] = (1_000_000, 4_000_000), seconds: float = 2.0) -> list[BusRow]:
    """Cycles per second against the emulated chain, beside the wire-time ceiling."""
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.emulator import Emulator
    from motionkit.profiles import load_robot

    robot = load_robot(robot_path)
    rows = []
    servos = len(robot.joints)
    for baud in bauds:
        with Emulator(robot_path, extra=["--baud", str(baud)]) as emu, DynamixelBus(robot, emu.port, baud=baud) as bus:
            goals = bus.read_state().positions_rad
            for name, read in (("sync write", False), ("sync write + fast sync read", True)):
                time.sleep(0.1)  # let the line drain what the last measurement queued
                bus.read_state()
                count, start = 0, time.perf_counter()
                while time.perf_counter() - start < seconds:
                    bus.write_goals(goals)
                    if read:
                        bus.read_state()
                    count += 1
                cycle = (time.perf_counter() - start) / count
                wire = ceiling_s(servos, baud, 8 if read else None)
                rows.append(BusRow(baud, name, 1 / cycle, 1 / wire, (cycle - wire) * 1e6))
    return rows


def render_bus(rows: list[BusRow]) -> str:
    """The bus rows as a table, with a line saying what the ceiling is."""
    head = ("baud", "workload", "cycles/s", "ceiling", "of it", "beyond wire us")
    cells = [
        (
            r.baud,
            r.workload,
            f"{r.cycles_per_s:.0f}",
            f"{r.ceiling_per_s:.0f}",
            f"{r.fraction:.0%}",
            f"{r.host_overhead_us:.0f}",
        )
        for r in rows
    ]
    note = (
        "(ceiling: the packets' wire time at 10 bits a byte, return delay 0; the read is Present Velocity and "
        "Present Position, 8 bytes a servo. 'beyond wire' is the cycle's time beyond the wire's: the host's "
        "work and the emulator's turnaround together.)"
    )
    return table(head, cells, align="rl", notes=[note])


@dataclass(frozen=True)
class SplitRow:
    """Cycles per second of write + read, one bus of all the servos against several of a share each."""

    line: str  # "wire model" or "emulated chains"
    layout: str
    cycles_per_s: float


@contextlib.contextmanager
def split_buses(robot: Robot, line: str) -> Iterator[PipelinedBus]:
    """``robot``'s buses open as one, on the wire model or on emulated chains (``line``)."""
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.bus.multi import MultiBus, opened
    from motionkit.emulator import emulated_ports

    with contextlib.ExitStack() as stack:
        if line == "emulated chains":
            yield stack.enter_context(opened(robot, emulated_ports(robot, stack)))
            return
        buses: dict[str, PipelinedBus] = {}
        for bus in robot.buses:
            one = robot.on_bus(bus.name)
            buses[bus.name] = stack.enter_context(DynamixelBus(one, "wire", port_factory=_wire(one, bus.baud)))
        yield next(iter(buses.values())) if len(buses) == 1 else MultiBus(robot, buses)


def split_rows(robot: Robot, split: Robot, seconds: float = 2.0, emulated: bool = True) -> list[SplitRow]:
    """Sync write + state read, flat out, on ``robot`` (one bus) and ``split`` (the same servos
    on several buses, driven in lockstep), each on the in-process wire model and (``emulated``)
    on emulated chains, one process a bus."""

    def flat_out(bus: PipelinedBus) -> float:
        goals = bus.read_state().positions_rad
        time.sleep(0.05)
        count, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            bus.write_goals(goals)
            bus.request_state(velocities=False)
            bus.collect_state()
            count += 1
        return count / (time.perf_counter() - start)

    rows = []
    lines = ("wire model", "emulated chains") if emulated else ("wire model",)
    for line in lines:
        for layout, which in ((f"1 bus of {len(robot.joints)}", robot), (layout_name(split), split)):
            with split_buses(which, line) as bus:
                rows.append(SplitRow(line, layout, flat_out(bus)))
    return rows


SPLIT_TARGET = 1.8  # several buses of a share each against one of all: at least this many times its rate


def split_met(rows: list[SplitRow], line: str = "wire model") -> bool:
    """Whether the split layout of ``line`` reaches :data:`SPLIT_TARGET` times the single bus."""
    ours = [r for r in rows if r.line == line]
    return len(ours) == 2 and ours[1].cycles_per_s >= SPLIT_TARGET * ours[0].cycles_per_s


def _wire(robot: Robot, baud: int) -> Callable[[str], WirePort]:
    port = WirePort(robot, baud)
    return lambda _name: port


def layout_name(robot: Robot) -> str:
    sizes = [len(robot.bus_indices(b.name)) for b in robot.buses]
    return f"{len(sizes)} buses of {'+'.join(str(n) for n in sizes)}"


def split_robot(robot: Robot, folder: Path, buses: int = 2) -> Robot:
    """``robot``'s servos dealt out in robot order onto ``buses`` buses of its protocol and
    baud rate, written as ``folder/robot.toml`` (for the emulators) and loaded from there."""
    from dataclasses import replace

    from motionkit.profiles.robot import Bus, load_robot, robot_toml

    one = robot.bus
    names = [f"bus{k + 1}" for k in range(buses)]
    share = -(-len(robot.joints) // buses)
    joints = tuple(replace(j, bus=names[k // share]) for k, j in enumerate(robot.joints))
    split = replace(robot, buses=tuple(Bus(n, one.protocol, one.baud) for n in names), joints=joints)
    path = folder / "robot.toml"
    path.write_text(robot_toml(split), encoding="utf-8")
    return load_robot(path)


def render_split(rows: list[SplitRow]) -> str:
    """The split rows as a table: each layout's rate and its ratio to one bus on the same line."""
    base: dict[str, float] = {}
    cells = []
    for r in rows:
        base.setdefault(r.line, r.cycles_per_s)
        cells.append((r.line, r.layout, f"{r.cycles_per_s:.0f}", f"{r.cycles_per_s / base[r.line]:.2f}"))
    note = (
        "(write goals + read positions, flat out. wire model: the lines in this process, each answer arriving "
        "by its wire time; emulated chains: one emulator process a bus, which on a machine with fewer cores "
        "than buses + 1 compete with the host for the CPU)"
    )
    return table(("line", "layout", "cycles/s", "x 1 bus"), cells, align="ll", notes=[note])
