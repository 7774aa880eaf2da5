"""The emulator as any client sees it: what ROBOTIS's own DynamixelSDK example programs do
(``python/tests/protocol2_0`` and ``protocol1_0``: read_write, sync_read_write, bulk_read_write,
fast_sync_read, fast_bulk_read, indirect_address, clear_multi_turn, factory_reset, reboot, ping;
for Protocol 1.0 read_write, sync_write, factory_reset), written here from their documented
behaviour and run with the real SDK over the pseudo-terminal, against the hexapod (XL430-W250,
Protocol 2.0) and bioloid (AX-12A, Protocol 1.0) profiles; then what the e-manual says a servo
does with a goal out of range, at another baud rate, in another operating mode.

The examples poll back to back until a servo is within 20 pulses of its goal; here each such
loop is bounded by a count of reads, never by the clock, and what is asserted is what was read.
"""

from __future__ import annotations

import itertools
import json
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import serial
from dynamixel_sdk import (
    COMM_RX_TIMEOUT,
    COMM_SUCCESS,
    DXL_HIBYTE,
    DXL_HIWORD,
    DXL_LOBYTE,
    DXL_LOWORD,
    GroupBulkRead,
    GroupBulkWrite,
    GroupSyncRead,
    GroupSyncWrite,
    PacketHandler,
    PortHandler,
)

from motionkit.bus.dynamixel import protocol, wire
from motionkit.emulator import Emulator
from tests.chains import sdk_chain
from tests.paths import BIOLOID, HEXAPOD, PAN_TILT

# X series (the SDK examples' X_SERIES addresses)
OPERATING_MODE, TORQUE, LED, GOAL_VELOCITY, GOAL, MOVING, PRESENT_VELOCITY, PRESENT = (
    11,
    64,
    65,
    104,
    116,
    122,
    128,
    132,
)
BAUD_RATE, VELOCITY_LIMIT = 8, 44
INDIRECT_FOR_WRITE, INDIRECT_FOR_READ, INDIRECT_DATA_WRITE, INDIRECT_DATA_READ = 168, 178, 224, 229
# AX-12A (e-manual control table)
AX_TORQUE, AX_GOAL, AX_PRESENT, AX_RETURN_DELAY, AX_BAUD, AX_CW_LIMIT = 24, 30, 36, 5, 4, 6
THRESHOLD = 20  # DXL_MOVING_STATUS_THRESHOLD of the examples
READS = 5000  # a loop that has not arrived after this many back-to-back reads has failed
DATA_LIMIT_ERROR, DATA_RANGE_ERROR, RESULT_FAIL = 6, 4, 1
AX_ANGLE_LIMIT_BIT, AX_RANGE_BIT = 0x02, 0x08


def signed(value: int) -> int:
    return value - (1 << 32) if value >= 1 << 31 else value


def four_bytes(value: int) -> list[int]:
    return [
        DXL_LOBYTE(DXL_LOWORD(value)),
        DXL_HIBYTE(DXL_LOWORD(value)),
        DXL_LOBYTE(DXL_HIWORD(value)),
        DXL_HIBYTE(DXL_HIWORD(value)),
    ]


@pytest.fixture
def x_port(tmp_path: Path) -> Iterator[tuple[PortHandler, PacketHandler, Emulator]]:
    with sdk_chain(HEXAPOD, trace=tmp_path / "trace.jsonl") as chain:
        yield chain


@pytest.fixture
def ax_port() -> Iterator[tuple[PortHandler, PacketHandler, Emulator]]:
    with sdk_chain(BIOLOID, protocol=1) as chain:
        yield chain


def poll_until_there(read: object, goal: int) -> list[int]:
    """Read back to back, as the examples do, until within THRESHOLD of ``goal``: every value read."""
    seen: list[int] = []
    for _ in range(READS):
        value, result, error = read()  # type: ignore[operator]
        assert (result, error) == (COMM_SUCCESS, 0)
        seen.append(value)
        if abs(goal - value) <= THRESHOLD:
            return seen
    raise AssertionError(f"never within {THRESHOLD} of {goal} in {READS} reads; last {seen[-3:]}")


@pytest.mark.realtime
def test_read_write_sees_the_servo_move_while_polled_back_to_back(
    x_port: tuple[PortHandler, PacketHandler, Emulator],
) -> None:
    port, ph, _ = x_port
    assert ph.write1ByteTxRx(port, 1, TORQUE, 1) == (COMM_SUCCESS, 0)
    for goal in (2048 + 1500, 2048 - 1500):
        start = ph.read4ByteTxRx(port, 1, PRESENT)[0]
        assert ph.write4ByteTxRx(port, 1, GOAL, goal) == (COMM_SUCCESS, 0)
        seen = poll_until_there(lambda: ph.read4ByteTxRx(port, 1, PRESENT), goal)
        # the position follows the servo model period by period, read after read: it never
        # freezes at the start, and every reading is on the way (the host's pace is not asserted)
        assert len(set(seen)) > 10
        direction = 1 if goal > start else -1
        assert all(direction * (b - a) >= -1 for a, b in itertools.pairwise(seen))
    assert ph.write1ByteTxRx(port, 1, TORQUE, 0) == (COMM_SUCCESS, 0)


@pytest.mark.realtime
def test_the_servo_moves_while_the_host_is_quiet(x_port: tuple[PortHandler, PacketHandler, Emulator]) -> None:
    port, ph, emu = x_port
    assert ph.write1ByteTxRx(port, 3, TORQUE, 1) == (COMM_SUCCESS, 0)
    assert ph.write4ByteTxRx(port, 3, GOAL, 2048 + 900) == (COMM_SUCCESS, 0)
    time.sleep(1.5)  # the host says nothing; a servo's controller runs anyway
    value, result, error = ph.read4ByteTxRx(port, 3, PRESENT)
    assert (result, error) == (COMM_SUCCESS, 0)
    assert abs(value - (2048 + 900)) <= 2
    assert emu.stats()["replies"] >= 3


@pytest.mark.realtime
def test_sync_read_write(x_port: tuple[PortHandler, PacketHandler, Emulator]) -> None:
    port, ph, _ = x_port
    write, read = GroupSyncWrite(port, ph, GOAL, 4), GroupSyncRead(port, ph, PRESENT, 4)
    for servo_id in (1, 2):
        assert ph.write1ByteTxRx(port, servo_id, TORQUE, 1) == (COMM_SUCCESS, 0)
        assert read.addParam(servo_id)
    goals = {1: 2048 + 400, 2: 2048 - 300}
    for servo_id, goal in goals.items():
        assert write.addParam(servo_id, four_bytes(goal))
    assert write.txPacket() == COMM_SUCCESS
    for _ in range(READS):
        assert read.txRxPacket() == COMM_SUCCESS
        assert read.isAvailable(1, PRESENT, 4) and read.isAvailable(2, PRESENT, 4)
        present = {i: read.getData(i, PRESENT, 4) for i in goals}
        if all(abs(goals[i] - present[i]) <= THRESHOLD for i in goals):
            break
    else:
        raise AssertionError(f"not there: {present}")


@pytest.mark.realtime
def test_fast_sync_read(x_port: tuple[PortHandler, PacketHandler, Emulator]) -> None:
    port, ph, _ = x_port
    read = GroupSyncRead(port, ph, PRESENT, 4)
    for servo_id in (4, 5, 6):
        assert ph.write1ByteTxRx(port, servo_id, TORQUE, 1) == (COMM_SUCCESS, 0)
        assert read.addParam(servo_id)
    assert ph.write4ByteTxRx(port, 5, GOAL, 2048 + 500) == (COMM_SUCCESS, 0)
    for _ in range(READS):
        assert read.fastSyncRead() == COMM_SUCCESS
        positions = [read.getData(i, PRESENT, 4) for i in (4, 5, 6)]
        if abs(positions[1] - (2048 + 500)) <= THRESHOLD:
            break
    else:
        raise AssertionError(f"not there: {positions}")
    assert abs(positions[0] - 2048) <= 2 and abs(positions[2] - 2048) <= 2


@pytest.mark.realtime
def test_bulk_read_write_and_fast_bulk_read(x_port: tuple[PortHandler, PacketHandler, Emulator]) -> None:
    port, ph, _ = x_port
    for servo_id in (1, 2):
        assert ph.write1ByteTxRx(port, servo_id, TORQUE, 1) == (COMM_SUCCESS, 0)
    write, read = GroupBulkWrite(port, ph), GroupBulkRead(port, ph)
    assert write.addParam(1, GOAL, 4, four_bytes(2048 + 300))
    assert write.addParam(2, LED, 1, [1])
    assert write.txPacket() == COMM_SUCCESS
    assert read.addParam(1, PRESENT, 4) and read.addParam(2, LED, 1)
    for fast in (False, True):
        for _ in range(READS):
            assert (read.fastBulkRead() if fast else read.txRxPacket()) == COMM_SUCCESS
            assert read.isAvailable(1, PRESENT, 4) and read.isAvailable(2, LED, 1)
            if abs(read.getData(1, PRESENT, 4) - (2048 + 300)) <= THRESHOLD:
                break
        else:
            raise AssertionError("servo 1 never arrived")
        assert read.getData(2, LED, 1) == 1


@pytest.mark.realtime
def test_indirect_addresses_map_goal_led_present_and_moving(
    x_port: tuple[PortHandler, PacketHandler, Emulator],
) -> None:
    port, ph, _ = x_port
    servo = 7
    assert ph.write1ByteTxRx(port, servo, TORQUE, 0) == (COMM_SUCCESS, 0)
    for n, target in enumerate([GOAL, GOAL + 1, GOAL + 2, GOAL + 3, LED]):
        assert ph.write2ByteTxRx(port, servo, INDIRECT_FOR_WRITE + 2 * n, target) == (COMM_SUCCESS, 0)
    for n, target in enumerate([PRESENT, PRESENT + 1, PRESENT + 2, PRESENT + 3, MOVING]):
        assert ph.write2ByteTxRx(port, servo, INDIRECT_FOR_READ + 2 * n, target) == (COMM_SUCCESS, 0)
    assert ph.write1ByteTxRx(port, servo, TORQUE, 1) == (COMM_SUCCESS, 0)
    write, read = GroupSyncWrite(port, ph, INDIRECT_DATA_WRITE, 5), GroupSyncRead(port, ph, INDIRECT_DATA_READ, 5)
    assert read.addParam(servo)
    goal = 2048 + 450
    assert write.addParam(servo, [*four_bytes(goal), 1])
    assert write.txPacket() == COMM_SUCCESS
    moving_seen = False
    for _ in range(READS):
        assert read.txRxPacket() == COMM_SUCCESS
        present, moving = read.getData(servo, INDIRECT_DATA_READ, 4), read.getData(servo, INDIRECT_DATA_READ + 4, 1)
        moving_seen |= moving == 1
        if abs(goal - present) <= THRESHOLD:
            break
    else:
        raise AssertionError(f"never arrived through the indirect data: {present}")
    assert moving_seen
    # what the indirect data wrote is in the fields themselves, and reads agree both ways
    assert ph.read4ByteTxRx(port, servo, GOAL)[0] == goal
    assert ph.read1ByteTxRx(port, servo, LED)[0] == 1
    direct = ph.read4ByteTxRx(port, servo, PRESENT)[0]
    assert abs(ph.read4ByteTxRx(port, servo, INDIRECT_DATA_READ)[0] - direct) <= 2
    # an Indirect Address outside 64..661 is refused, as is writing through it to a read-only field
    assert ph.write1ByteTxRx(port, servo, TORQUE, 0) == (COMM_SUCCESS, 0)
    assert ph.write2ByteTxRx(port, servo, INDIRECT_FOR_WRITE, 10) == (COMM_SUCCESS, DATA_RANGE_ERROR)
    assert ph.write1ByteTxRx(port, servo, INDIRECT_DATA_READ, 0) == (COMM_SUCCESS, 7)  # maps Present Position


@pytest.mark.realtime
def test_clear_multi_turn_in_extended_position_mode(x_port: tuple[PortHandler, PacketHandler, Emulator]) -> None:
    port, ph, _ = x_port
    servo = 9
    assert ph.write1ByteTxRx(port, servo, OPERATING_MODE, 4) == (COMM_SUCCESS, 0)
    assert ph.write1ByteTxRx(port, servo, TORQUE, 1) == (COMM_SUCCESS, 0)
    assert ph.write4ByteTxRx(port, servo, GOAL, 1_048_575) == (COMM_SUCCESS, 0)  # 256 turns
    for _ in range(READS):
        present = signed(ph.read4ByteTxRx(port, servo, PRESENT)[0])
        if present > 4096 + 1500:  # past a full turn: extended mode runs past 4095
            break
    else:
        raise AssertionError(f"never past one turn: {present}")
    assert ph.clearMultiTurn(port, servo) == (COMM_SUCCESS, RESULT_FAIL)  # moving: refused
    assert ph.write4ByteTxRx(port, servo, GOAL, present) == (COMM_SUCCESS, 0)  # stop, as the example does
    still = 0
    for _ in range(READS):  # stopped: Moving reads 0 many times running (not just at a turning point)
        moving, result, _ = ph.read1ByteTxRx(port, servo, MOVING)
        still = still + 1 if (result, moving) == (COMM_SUCCESS, 0) else 0
        if still == 50:
            break
    else:
        raise AssertionError("the servo never came to rest")
    stopped = signed(ph.read4ByteTxRx(port, servo, PRESENT)[0])
    assert ph.clearMultiTurn(port, servo) == (COMM_SUCCESS, 0)
    cleared = signed(ph.read4ByteTxRx(port, servo, PRESENT)[0])
    assert 0 <= cleared < 4096 and abs(cleared - stopped % 4096) <= 2
    # the goal moved with it: the servo holds where it is instead of spinning back
    assert signed(ph.read4ByteTxRx(port, servo, GOAL)[0]) == present - 4096 * round((stopped - cleared) / 4096)
    assert ph.write4ByteTxRx(port, servo, GOAL, 1_048_576) == (COMM_SUCCESS, DATA_RANGE_ERROR)


@pytest.mark.realtime
def test_factory_reset_keeps_what_its_option_says(x_port: tuple[PortHandler, PacketHandler, Emulator]) -> None:
    port, ph, _ = x_port
    assert ph.read1ByteTxRx(port, 1, BAUD_RATE)[0] == 3  # the register says the rate served: 1 Mbps
    assert ph.write1ByteTxRx(port, 1, 9, 10) == (COMM_SUCCESS, 0)  # Return Delay Time
    assert ph.factoryReset(port, 1, 0x02) == (COMM_SUCCESS, 0)  # all but ID and baud rate
    assert ph.read1ByteTxRx(port, 1, 9)[0] == 250 and ph.read1ByteTxRx(port, 1, BAUD_RATE)[0] == 3
    assert ph.factoryReset(port, 0xFE, 0xFF)[0] == COMM_SUCCESS  # broadcast "all": ignored (firmware >= 42)
    assert ph.ping(port, 18)[1:] == (COMM_SUCCESS, 0)
    assert ph.factoryReset(port, 1, 0x01) == (COMM_SUCCESS, 0)  # all but the ID: back to 57600 baud
    assert ph.ping(port, 1)[1] == COMM_RX_TIMEOUT  # at 1 Mbps it hears noise now
    assert port.setBaudRate(57600)
    assert ph.ping(port, 1)[1:] == (COMM_SUCCESS, 0)
    assert ph.ping(port, 2)[1] == COMM_RX_TIMEOUT  # the others are still at 1 Mbps
    assert ph.write1ByteTxRx(port, 1, BAUD_RATE, 3) == (COMM_SUCCESS, 0)  # the example sets it back
    assert port.setBaudRate(1_000_000)
    assert ph.read1ByteTxRx(port, 1, BAUD_RATE) == (3, COMM_SUCCESS, 0)


@pytest.mark.realtime
def test_reboot_resets_the_ram_and_keeps_the_eeprom(x_port: tuple[PortHandler, PacketHandler, Emulator]) -> None:
    port, ph, _ = x_port
    assert ph.write1ByteTxRx(port, 2, 9, 20) == (COMM_SUCCESS, 0)  # EEPROM: Return Delay Time
    assert ph.write1ByteTxRx(port, 2, LED, 1) == (COMM_SUCCESS, 0)
    assert ph.write1ByteTxRx(port, 2, TORQUE, 1) == (COMM_SUCCESS, 0)
    assert ph.reboot(port, 2) == (COMM_SUCCESS, 0)
    assert ph.read1ByteTxRx(port, 2, TORQUE)[0] == 0 and ph.read1ByteTxRx(port, 2, LED)[0] == 0
    assert ph.read1ByteTxRx(port, 2, 9)[0] == 20


@pytest.mark.realtime
def test_goals_beyond_the_limits_are_refused_and_do_not_move_the_servo(
    x_port: tuple[PortHandler, PacketHandler, Emulator],
) -> None:
    port, ph, _ = x_port
    assert ph.write1ByteTxRx(port, 4, TORQUE, 1) == (COMM_SUCCESS, 0)
    before = ph.read4ByteTxRx(port, 4, PRESENT)[0]
    assert ph.write4ByteTxRx(port, 4, GOAL, 5000) == (COMM_SUCCESS, DATA_LIMIT_ERROR)
    assert ph.read4ByteTxRx(port, 4, GOAL)[0] == before  # the goal is still where torque-on put it
    assert ph.write1ByteTxRx(port, 4, TORQUE, 0) == (COMM_SUCCESS, 0)
    assert ph.write4ByteTxRx(port, 4, 48, 3000) == (COMM_SUCCESS, 0)  # Max Position Limit
    assert ph.write1ByteTxRx(port, 4, TORQUE, 1) == (COMM_SUCCESS, 0)
    assert ph.write4ByteTxRx(port, 4, GOAL, 3001) == (COMM_SUCCESS, DATA_LIMIT_ERROR)
    assert ph.write4ByteTxRx(port, 4, GOAL, 3000) == (COMM_SUCCESS, 0)
    assert ph.write1ByteTxRx(port, 4, TORQUE, 2) == (COMM_SUCCESS, DATA_RANGE_ERROR)
    assert ph.write1ByteTxRx(port, 4, TORQUE, 0) == (COMM_SUCCESS, 0)
    assert ph.write1ByteTxRx(port, 4, OPERATING_MODE, 2) == (COMM_SUCCESS, DATA_RANGE_ERROR)


@pytest.mark.realtime
def test_velocity_mode_holds_the_goal_velocity(x_port: tuple[PortHandler, PacketHandler, Emulator]) -> None:
    port, ph, _ = x_port
    servo = 11
    assert ph.write1ByteTxRx(port, servo, OPERATING_MODE, 1) == (COMM_SUCCESS, 0)
    assert ph.write1ByteTxRx(port, servo, TORQUE, 1) == (COMM_SUCCESS, 0)
    limit = ph.read4ByteTxRx(port, servo, VELOCITY_LIMIT)[0]
    assert ph.write4ByteTxRx(port, servo, GOAL_VELOCITY, limit + 1) == (COMM_SUCCESS, DATA_LIMIT_ERROR)
    assert ph.write4ByteTxRx(port, servo, GOAL_VELOCITY, 100) == (COMM_SUCCESS, 0)  # 22.9 rev/min
    velocities = [signed(ph.read4ByteTxRx(port, servo, PRESENT_VELOCITY)[0]) for _ in range(1500)]
    assert abs(sum(velocities[-100:]) / 100 - 100) <= 3  # settled on the goal velocity
    for _ in range(READS):  # on past a full turn: velocity mode has no position limit
        if signed(ph.read4ByteTxRx(port, servo, PRESENT)[0]) > 4096 + 100:
            break
    else:
        raise AssertionError("velocity mode stopped short of a full turn")


@pytest.mark.realtime
def test_a_host_at_another_baud_rate_is_not_heard(x_port: tuple[PortHandler, PacketHandler, Emulator]) -> None:
    port, ph, _ = x_port
    for baud in (57600, 115200, 2_000_000, 4_000_000):
        assert port.setBaudRate(baud)
        assert ph.ping(port, 1)[1] == COMM_RX_TIMEOUT, baud
    assert port.setBaudRate(1_000_000)
    assert ph.ping(port, 1) == (1060, COMM_SUCCESS, 0)


@pytest.mark.realtime
def test_a_client_that_flushes_before_every_instruction_loses_no_answer(tmp_path: Path) -> None:
    """pypot's way: flush both directions, write, then read the answer if one is due. Every
    instruction reaches the servos and every answer the host, at the wire's pace."""
    trace = tmp_path / "trace.jsonl"
    with Emulator(PAN_TILT, trace=trace) as emu:
        line = serial.Serial(emu.port, 1_000_000, timeout=0.2)
        line.write(wire.packet2(1, protocol.PING))
        assert len(line.read(14)) == 14
        assert emu.stats()["flushes"] == 0.0  # not yet: the line is not polled for it
        answers = []
        for i in range(200):
            line.reset_input_buffer()
            line.reset_output_buffer()
            goal = (2048 + i).to_bytes(4, "little")
            line.write(wire.packet2(1, protocol.WRITE, GOAL.to_bytes(2, "little") + goal))
            answers.append(line.read(11))
            line.reset_input_buffer()
            line.reset_output_buffer()
            line.write(wire.packet2(1, protocol.READ, GOAL.to_bytes(2, "little") + (4).to_bytes(2, "little")))
            answers.append(line.read(15))
        assert emu.stats()["flushes"] == 1.0  # told by the pseudo-terminal: polled after traffic
        line.close()
    parser = wire.Parser2(status=True)
    statuses = [p for a in answers for p in parser.feed(a)]
    assert len(statuses) == 400 and all(isinstance(p, wire.Packet) and p.error == 0 for p in statuses)
    goals_read = [int.from_bytes(p.params, "little") for p in statuses[1::2] if isinstance(p, wire.Packet)]
    assert goals_read == [2048 + i for i in range(200)]
    records = [json.loads(line) for line in trace.read_text().splitlines()]
    assert [r["instruction"] for r in records] == ["ping", *["write", "read"] * 200]


@pytest.mark.realtime
def test_ax12_read_write_sync_write_and_factory_reset(ax_port: tuple[PortHandler, PacketHandler, Emulator]) -> None:
    port, ph, _ = ax_port
    assert ph.read1ByteTxRx(port, 1, 2)[0] == 24  # its own firmware, not an X series one
    assert ph.read1ByteTxRx(port, 1, AX_BAUD)[0] == 1  # 2,000,000 / (1 + 1): the 1 Mbps served
    # a goal with torque off does not move it (the e-manual: only Torque Enable turns torque on)
    start = ph.read2ByteTxRx(port, 1, AX_PRESENT)[0]
    assert ph.write2ByteTxRx(port, 1, AX_GOAL, start + 100) == (COMM_SUCCESS, 0)
    assert all(abs(ph.read2ByteTxRx(port, 1, AX_PRESENT)[0] - start) <= 1 for _ in range(300))
    assert ph.read1ByteTxRx(port, 1, AX_TORQUE)[0] == 0
    # read_write: torque on, goal, poll until there
    assert ph.write1ByteTxRx(port, 1, AX_TORQUE, 1) == (COMM_SUCCESS, 0)
    assert ph.write2ByteTxRx(port, 1, AX_GOAL, 700) == (COMM_SUCCESS, 0)
    seen = poll_until_there(lambda: ph.read2ByteTxRx(port, 1, AX_PRESENT), 700)
    assert len(set(seen)) > 20
    # sync_write (Protocol 1.0's GroupSyncWrite) to two servos
    write = GroupSyncWrite(port, ph, AX_GOAL, 2)
    assert ph.write1ByteTxRx(port, 2, AX_TORQUE, 1) == (COMM_SUCCESS, 0)
    assert write.addParam(1, [DXL_LOBYTE(400), DXL_HIBYTE(400)]) and write.addParam(
        2, [DXL_LOBYTE(600), DXL_HIBYTE(600)]
    )
    assert write.txPacket() == COMM_SUCCESS
    poll_until_there(lambda: ph.read2ByteTxRx(port, 1, AX_PRESENT), 400)
    poll_until_there(lambda: ph.read2ByteTxRx(port, 2, AX_PRESENT), 600)
    # out of range: 2000 is beyond 0..1023 (Range Error), 5 below the CW Angle Limit (Angle Limit Error)
    assert ph.write2ByteTxRx(port, 1, AX_GOAL, 2000) == (COMM_SUCCESS, AX_RANGE_BIT)
    assert ph.write1ByteTxRx(port, 1, AX_TORQUE, 0) == (COMM_SUCCESS, 0)
    assert ph.write2ByteTxRx(port, 1, AX_CW_LIMIT, 100) == (COMM_SUCCESS, 0)
    assert ph.write2ByteTxRx(port, 1, AX_GOAL, 5) == (COMM_SUCCESS, AX_ANGLE_LIMIT_BIT)
    assert ph.read2ByteTxRx(port, 1, AX_GOAL)[0] != 5
    # factory reset (Protocol 1.0 has no option): everything back, the ID to 1
    assert ph.write1ByteTxRx(port, 3, AX_RETURN_DELAY, 10) == (COMM_SUCCESS, 0)
    assert ph.factoryReset(port, 3) == (COMM_SUCCESS, 0)
    assert ph.ping(port, 3)[1] == COMM_RX_TIMEOUT  # it answers to id 1 now (beside servo 1)
    assert ph.read1ByteTxRx(port, 1, AX_RETURN_DELAY)[0] in (0, 250)
    # no bulk read on an AX-12A: asked by id, it answers an Instruction Error
    port.clearPort()
    port.writePort(list(wire.packet1(2, 0x92, bytes([0, 2, 2, AX_PRESENT]))))
    answer = b""
    deadline = time.monotonic() + 5.0
    while len(answer) < 6 and time.monotonic() < deadline:
        answer += bytes(port.readPort(64))
    (status,) = wire.Parser1(status=True).feed(answer)
    assert isinstance(status, wire.Packet) and status.error == 0x40


# The e-manual's example packets (Protocol 2.0, "Instruction Details"): two XM430-W210 with model
# number 1030 and firmware 38, each instruction's bytes in, the status packets' bytes out.
MANUAL_CHAIN = """
[robot]
name = "manual"
[bus]
protocol = 2
baud = 1000000
[[joint]]
name = "a"
id = 1
model = "XM430-W210"
min_deg = -90.0
max_deg = 90.0
max_velocity_deg_s = 100.0
max_acceleration_deg_s2 = 500.0
[[joint]]
name = "b"
id = 2
model = "XM430-W210"
min_deg = -90.0
max_deg = 90.0
max_velocity_deg_s = 100.0
max_acceleration_deg_s2 = 500.0
"""
STATUS_OK_1 = "FF FF FD 00 01 04 00 55 00 A1 0C"
MANUAL_EXAMPLES = [
    ("ping", "FF FF FD 00 01 03 00 01 19 4E", ["FF FF FD 00 01 07 00 55 00 06 04 26 65 5D"]),
    (
        "broadcast ping",
        "FF FF FD 00 FE 03 00 01 31 42",
        ["FF FF FD 00 01 07 00 55 00 06 04 26 65 5D", "FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D"],
    ),
    ("read", "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15", ["FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0"]),
    ("write", "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89", [STATUS_OK_1]),
    ("reg write", "FF FF FD 00 01 09 00 04 68 00 C8 00 00 00 AE 8E", [STATUS_OK_1]),
    ("action", "FF FF FD 00 01 03 00 05 02 CE", [STATUS_OK_1]),
    ("clear", "FF FF FD 00 01 08 00 10 01 44 58 4C 22 B1 DC", [STATUS_OK_1]),
    ("reboot", "FF FF FD 00 01 03 00 08 2F 4E", [STATUS_OK_1]),
    (
        "sync read",
        "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA",
        ["FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0", "FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE"],
    ),
    ("sync write", "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87", []),
    (
        "bulk read",
        "FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05",
        ["FF FF FD 00 01 06 00 55 00 77 00 C3 69", "FF FF FD 00 02 05 00 55 00 24 8B A9"],
    ),
    ("factory reset", "FF FF FD 00 01 04 00 06 01 A1 E6", [STATUS_OK_1]),
]


@pytest.mark.parametrize(("what", "instruction", "statuses"), MANUAL_EXAMPLES, ids=[e[0] for e in MANUAL_EXAMPLES])
def test_each_instruction_answers_the_e_manuals_example(
    tmp_path: Path, what: str, instruction: str, statuses: list[str]
) -> None:
    from motionkit.emulator.chain import ServoChain
    from motionkit.profiles import load_robot

    (tmp_path / "robot.toml").write_text(MANUAL_CHAIN)
    # firmware 38 as the examples say, but for Clear, which needs v42 (the e-manual, "Clear")
    chain = ServoChain(load_robot(tmp_path / "robot.toml"), firmware=42 if what == "clear" else 38)
    chain.physics.position[:] = [(166 - 2048) * chain.rad_per_tick[0], (2079 - 2048) * chain.rad_per_tick[1]]
    for regs, volts, celsius in zip(chain.registers, (119, 120), (30, 36), strict=True):
        regs.memory[144:147] = volts.to_bytes(2, "little") + bytes([celsius])  # the example's conditions
    chain.published = False
    if what == "action":
        chain.handle(wire.Parser2().feed(bytes.fromhex(MANUAL_EXAMPLES[4][1]))[0], 0.0)
    (packet,) = wire.Parser2().feed(bytes.fromhex(instruction))
    replies = chain.handle(packet, 0.001)
    assert [r.data.hex(" ").upper() for r in replies] == statuses
