"""How promptly the emulator answers: the real SDK polling it back to back, and coming back to it
after quiet spells, beside the wire time of the same exchange measured in the same run.

Each workload runs against a fresh ``motionkit emulate`` of the hexapod (18 x XL430-W250 at
1 Mbps). A round trip is the SDK's whole ``TxRx`` call on the host; the ideal is the wire time of
the instruction and of its answer (10 bits a byte) with Return Delay Time 0; what is beyond it is
the host's work, the emulator's turnaround and the two processes' scheduling. The emulator says
itself how late each reply went out past the time it was due (``Emulator.stats``).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np

from motionkit.bus.dynamixel.protocol import fast_read_bytes, wire_time_s
from motionkit.files import shipped
from motionkit.servo_models import lookup

BAUD = 1_000_000  # the hexapod's
ROBOT = shipped("hexapod/robot.toml")
_TABLE = lookup("XL430-W250").control_table  # the hexapod's servos
TORQUE, RETURN_DELAY, GOAL, PRESENT = (
    _TABLE[name][0] for name in ("Torque Enable", "Return Delay Time", "Goal Position", "Present Position")
)


@dataclass(frozen=True)
class LatencyRow:
    """One workload of ``motionkit bench emulator``: round trips, the wire's time, the replies' lateness."""

    workload: str
    exchanges: int
    round_trip_p50_us: float
    round_trip_p99_us: float
    wire_us: float
    late_p50_us: float
    late_p99_us: float
    late_max_us: float
    moved: str  # how often a reading differed from the one before, while the servo moved


def _percentile(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q)) if values else float("nan")


def latency_rows(reads: int = 2000, quiet_reads: int = 10, quiet_s: float = 0.5) -> list[LatencyRow]:
    """Back-to-back single reads of a moving servo, reads after ``quiet_s`` of silence, and
    back-to-back fast sync reads of all 18 servos."""
    from dynamixel_sdk import COMM_SUCCESS, GroupSyncRead, PacketHandler, PortHandler

    from motionkit.emulator import Emulator

    rows = []
    for workload in ("read, back to back", f"read after {quiet_s:g} s quiet", "fast sync read x18, back to back"):
        with Emulator(ROBOT) as emu:
            port = PortHandler(emu.port)
            if not (port.openPort() and port.setBaudRate(BAUD)):
                raise OSError(f"cannot open the emulator's port {emu.port}")
            ph = PacketHandler(2.0)
            for servo_id in range(1, 19):
                ph.write1ByteTxRx(port, servo_id, RETURN_DELAY, 0)
            ph.write1ByteTxRx(port, 1, TORQUE, 1)
            trips: list[float] = []
            values: list[int] = []
            if workload.startswith("fast"):
                group = GroupSyncRead(port, ph, PRESENT, 4)
                for servo_id in range(1, 19):
                    group.addParam(servo_id)
                wire = wire_time_s(sum(fast_read_bytes(18, 4)), BAUD)
                for k in range(reads // 4):
                    if k % 200 == 0:
                        ph.write4ByteTxRx(port, 1, GOAL, 2048 + (1500 if k // 200 % 2 == 0 else -1500))
                    start = time.perf_counter()
                    ok = group.fastSyncRead() == COMM_SUCCESS
                    trips.append(time.perf_counter() - start)
                    if ok:
                        values.append(int(group.getData(1, PRESENT, 4)))
            else:
                wire = wire_time_s(14 + 15, BAUD)  # a Read of 4 bytes and its status packet
                count = reads if "back" in workload else quiet_reads
                for k in range(count):
                    if k % 400 == 0 or "quiet" in workload:
                        goal = 2048 + (1500 if (k // 400 if "back" in workload else k) % 2 == 0 else -1500)
                        ph.write4ByteTxRx(port, 1, GOAL, goal)
                    if "quiet" in workload:
                        time.sleep(quiet_s)  # the servo moves meanwhile; the line is silent
                    start = time.perf_counter()
                    value, result, _ = ph.read4ByteTxRx(port, 1, PRESENT)
                    trips.append(time.perf_counter() - start)
                    if result == COMM_SUCCESS:
                        values.append(int(value))
            stats = emu.stats()
            port.closePort()
        changed = sum(1 for a, b in itertools.pairwise(values) if a != b)
        rows.append(
            LatencyRow(
                workload,
                len(trips),
                _percentile(trips, 50) * 1e6,
                _percentile(trips, 99) * 1e6,
                wire * 1e6,
                stats.get("p50_us", float("nan")),
                stats.get("p99_us", float("nan")),
                stats.get("max_us", float("nan")),
                f"{changed} of {max(0, len(values) - 1)}",
            )
        )
    return rows


def render_latency(rows: list[LatencyRow]) -> str:
    """The latency rows as a Markdown table, with a note on what each column is."""
    lines = [
        "| workload | exchanges | round trip p50 | p99 | wire | beyond the wire p50 | replies late p50 | p99 | max |"
        " reading changed |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.workload} | {r.exchanges} | {r.round_trip_p50_us:.0f} µs | {r.round_trip_p99_us:.0f} µs |"
            f" {r.wire_us:.0f} µs | {r.round_trip_p50_us - r.wire_us:.0f} µs | {r.late_p50_us:.0f} µs |"
            f" {r.late_p99_us:.0f} µs | {r.late_max_us:.0f} µs | {r.moved} |"
        )
    lines.append(
        "(round trip: the SDK's TxRx call on the host; wire: the instruction's and the answer's bytes at 10 bits a "
        "byte, Return Delay Time 0; late: how long after it was due the emulator wrote each reply, by its own "
        "clock; reading changed: of consecutive reads of the moving servo 1, how many saw a new position.)"
    )
    return "\n".join(lines)
