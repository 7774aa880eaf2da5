"""The real dynamixel-sdk against the emulator on a pseudo-terminal, instruction by instruction."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import pytest
from dynamixel_sdk import (
    COMM_RX_TIMEOUT,
    COMM_SUCCESS,
    GroupBulkRead,
    GroupBulkWrite,
    GroupSyncRead,
    GroupSyncWrite,
    PacketHandler,
    PortHandler,
)

from motionkit.emulator import Emulator
from motionkit.errors import EmulatorError
from tests.chains import sdk_chain
from tests.paths import BIOLOID, HEXAPOD
from tests.registers import AX, X

TORQUE, GOAL, PRESENT = X["Torque Enable"], X["Goal Position"], X["Present Position"]
RETURN_DELAY, SRL, HW_ERROR = X["Return Delay Time"], X["Status Return Level"], X["Hardware Error Status"]


@pytest.fixture(scope="module")
def x_chain(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[PortHandler, PacketHandler, Path]]:
    trace = tmp_path_factory.mktemp("emu") / "trace.jsonl"
    with sdk_chain(HEXAPOD, trace=trace, extra=["--hardware-error", "18:0x20@0"]) as (port, handler, _):
        yield port, handler, trace


@pytest.mark.realtime
def test_ping_and_broadcast_ping(x_chain: tuple[PortHandler, PacketHandler, Path]) -> None:
    port, ph, _ = x_chain
    assert ph.ping(port, 1) == (1060, COMM_SUCCESS, 0)
    found, result = ph.broadcastPing(port)
    assert result == COMM_SUCCESS and sorted(found) == list(range(1, 19))
    assert found[3] == [1060, 52]
    assert ph.ping(port, 40)[1] == COMM_RX_TIMEOUT  # nobody there


@pytest.mark.realtime
def test_read_write_and_the_eeprom_lock(x_chain: tuple[PortHandler, PacketHandler, Path]) -> None:
    port, ph, _ = x_chain
    assert ph.read2ByteTxRx(port, 2, 0) == (1060, COMM_SUCCESS, 0)  # model number
    assert ph.read1ByteTxRx(port, 2, RETURN_DELAY)[0] == 250  # the e-manual's default
    assert ph.write1ByteTxRx(port, 2, RETURN_DELAY, 10) == (COMM_SUCCESS, 0)
    assert ph.read1ByteTxRx(port, 2, RETURN_DELAY)[0] == 10
    assert ph.write1ByteTxRx(port, 2, TORQUE, 1) == (COMM_SUCCESS, 0)
    assert ph.write1ByteTxRx(port, 2, RETURN_DELAY, 0) == (COMM_SUCCESS, 7)  # access error: torque is on
    assert ph.write4ByteTxRx(port, 2, PRESENT, 5) == (COMM_SUCCESS, 7)  # read-only
    assert ph.write1ByteTxRx(port, 2, TORQUE, 0) == (COMM_SUCCESS, 0)


@pytest.mark.realtime
def test_reg_write_waits_for_action(x_chain: tuple[PortHandler, PacketHandler, Path]) -> None:
    port, ph, _ = x_chain
    led = X["LED"]
    assert ph.regWriteTxRx(port, 3, led, 1, [1]) == (COMM_SUCCESS, 0)
    assert ph.read1ByteTxRx(port, 3, led)[0] == 0
    assert ph.read1ByteTxRx(port, 3, X["Registered Instruction"])[0] == 1
    ph.action(port, 0xFE)
    assert ph.read1ByteTxRx(port, 3, led)[0] == 1


@pytest.mark.realtime
def test_sync_write_then_sync_read_fast_sync_read_and_bulk_read(
    x_chain: tuple[PortHandler, PacketHandler, Path],
) -> None:
    port, ph, _ = x_chain
    writer = GroupSyncWrite(port, ph, 65, 1)
    for servo_id in (4, 5, 6):
        writer.addParam(servo_id, bytes([1]))
    assert writer.txPacket() == COMM_SUCCESS
    reader = GroupSyncRead(port, ph, 65, 1)
    for servo_id in (4, 5, 6):
        reader.addParam(servo_id)
    assert reader.txRxPacket() == COMM_SUCCESS
    assert [reader.getData(i, 65, 1) for i in (4, 5, 6)] == [1, 1, 1]
    assert reader.fastSyncRead() == COMM_SUCCESS
    assert [reader.getData(i, 65, 1) for i in (4, 5, 6)] == [1, 1, 1]
    bulk = GroupBulkRead(port, ph)
    assert bulk.addParam(4, 0, 2) and bulk.addParam(5, 65, 1)
    assert bulk.txRxPacket() == COMM_SUCCESS
    assert bulk.getData(4, 0, 2) == 1060 and bulk.getData(5, 65, 1) == 1


@pytest.mark.realtime
def test_bulk_write(x_chain: tuple[PortHandler, PacketHandler, Path]) -> None:
    port, ph, _ = x_chain
    bulk = GroupBulkWrite(port, ph)
    led, gain = X["LED"], X["Position P Gain"]
    assert bulk.addParam(7, led, 1, bytes([1])) and bulk.addParam(8, gain, 2, (700).to_bytes(2, "little"))
    assert bulk.txPacket() == COMM_SUCCESS
    assert ph.read1ByteTxRx(port, 7, led)[0] == 1 and ph.read2ByteTxRx(port, 8, gain)[0] == 700


@pytest.mark.realtime
def test_a_hardware_error_sets_the_alert_bit_and_reboot_clears_it(
    x_chain: tuple[PortHandler, PacketHandler, Path],
) -> None:
    port, ph, _ = x_chain
    bits, result, error = ph.read1ByteTxRx(port, 18, HW_ERROR)
    assert (bits, result) == (0x20, COMM_SUCCESS) and error & 0x80  # overload, alert
    assert ph.reboot(port, 18)[0] == COMM_SUCCESS
    assert ph.read1ByteTxRx(port, 18, HW_ERROR) == (0, COMM_SUCCESS, 0)


@pytest.mark.realtime
def test_status_return_level_zero_answers_only_ping(x_chain: tuple[PortHandler, PacketHandler, Path]) -> None:
    port, ph, _ = x_chain
    assert ph.write1ByteTxRx(port, 9, SRL, 0) == (COMM_SUCCESS, 0)  # answered: it arrived at level 2
    assert ph.write1ByteTxRx(port, 9, 65, 1)[0] == COMM_RX_TIMEOUT
    assert ph.read1ByteTxRx(port, 9, 65)[1] == COMM_RX_TIMEOUT
    assert ph.ping(port, 9)[1] == COMM_SUCCESS
    ph.write1ByteTxOnly(port, 9, SRL, 2)  # not answered: it arrived at level 0
    assert ph.read1ByteTxRx(port, 9, 65) == (1, COMM_SUCCESS, 0)


@pytest.mark.realtime
def test_the_trace_holds_every_instruction_decoded(x_chain: tuple[PortHandler, PacketHandler, Path]) -> None:
    port, ph, trace = x_chain
    led = X["LED"]
    # every instruction once, here (the test stands alone, in any order): each is answered
    assert ph.ping(port, 1)[1] == COMM_SUCCESS
    assert ph.read1ByteTxRx(port, 12, led)[1] == COMM_SUCCESS
    assert ph.write1ByteTxRx(port, 12, led, 0) == (COMM_SUCCESS, 0)
    assert ph.regWriteTxRx(port, 12, led, 1, [0]) == (COMM_SUCCESS, 0)
    ph.action(port, 12)
    reader = GroupSyncRead(port, ph, led, 1)
    assert reader.addParam(12) and reader.addParam(13)
    assert reader.txRxPacket() == COMM_SUCCESS and reader.fastSyncRead() == COMM_SUCCESS
    bulk = GroupBulkRead(port, ph)
    assert bulk.addParam(12, led, 1) and bulk.txRxPacket() == COMM_SUCCESS
    assert ph.reboot(port, 12)[0] == COMM_SUCCESS
    writer = GroupSyncWrite(port, ph, GOAL, 4)
    writer.addParam(10, (2100).to_bytes(4, "little"))
    writer.addParam(11, (1990).to_bytes(4, "little"))
    assert writer.txPacket() == COMM_SUCCESS
    ph.ping(port, 1)  # the trace is written as packets arrive
    records = [json.loads(line) for line in trace.read_text(encoding="utf-8").splitlines()]
    sync = [r for r in records if r["instruction"] == "sync_write" and r.get("address") == GOAL]
    assert sync[-1]["values"] == {"10": 2100, "11": 1990} and sync[-1]["length"] == 4
    assert all(r["t_s"] >= 0 for r in records)
    assert {"ping", "read", "write", "reg_write", "action", "sync_read", "fast_sync_read", "bulk_read", "reboot"} <= {
        r["instruction"] for r in records
    }


@pytest.mark.realtime
def test_protocol_1_ax12(tmp_path: Path) -> None:
    with Emulator(BIOLOID) as emu:
        port, ph = PortHandler(emu.port), PacketHandler(1.0)
        assert port.openPort() and port.setBaudRate(1_000_000)
        assert ph.ping(port, 1) == (12, COMM_SUCCESS, 0)  # the SDK reads the model number
        assert ph.read2ByteTxRx(port, 1, AX["CCW Angle Limit"]) == (1023, COMM_SUCCESS, 0)
        assert ph.write1ByteTxRx(port, 2, AX["Torque Enable"], 1) == (COMM_SUCCESS, 0)
        writer = GroupSyncWrite(port, ph, AX["Goal Position"], 2)
        writer.addParam(2, (600).to_bytes(2, "little"))
        assert writer.txPacket() == COMM_SUCCESS
        assert ph.read2ByteTxRx(port, 2, AX["Goal Position"]) == (600, COMM_SUCCESS, 0)
        # an EEPROM register with torque on: the range error bit
        assert ph.write1ByteTxRx(port, 2, AX["Return Delay Time"], 0)[1] == 0x08
        port.closePort()


@pytest.mark.realtime
def test_a_bad_robot_file_stops_the_emulator_with_its_message(tmp_path: Path) -> None:
    bad = tmp_path / "robot.toml"
    bad.write_text("[robot]\nname = 1\n", encoding="utf-8")
    with pytest.raises(EmulatorError, match=r"robot\.toml: missing key 'bus' in the robot file"), Emulator(bad):
        pass


@pytest.mark.realtime
def test_the_bus_watchdog_stops_a_servo_that_hears_nothing(x_chain: tuple[PortHandler, PacketHandler, Path]) -> None:
    import time

    port, ph, _ = x_chain
    servo, watchdog = 12, 98
    assert ph.write1ByteTxRx(port, servo, TORQUE, 1) == (COMM_SUCCESS, 0)
    assert ph.write1ByteTxRx(port, servo, watchdog, 5) == (COMM_SUCCESS, 0)  # 5 x 20 ms
    assert ph.write4ByteTxRx(port, servo, GOAL, 2100) == (COMM_SUCCESS, 0)  # heard in time
    time.sleep(0.3)  # silence, longer than the watchdog (it trips on the next packet at the latest)
    assert ph.write4ByteTxRx(port, servo, GOAL, 2200) == (COMM_SUCCESS, 4)  # refused
    assert ph.read1ByteTxRx(port, servo, watchdog)[0] == 0xFF  # -1: expired
    assert ph.write1ByteTxRx(port, servo, watchdog, 0) == (COMM_SUCCESS, 0)  # clears it
    assert ph.write4ByteTxRx(port, servo, GOAL, 2200) == (COMM_SUCCESS, 0)
    assert ph.write1ByteTxRx(port, servo, TORQUE, 0) == (COMM_SUCCESS, 0)


def _chain_packet(chain: object, instruction: int, servo_id: int, params: bytes) -> list[object]:
    from motionkit.bus.dynamixel import wire

    (packet,) = wire.Parser2().feed(wire.packet2(servo_id, instruction, params))
    return chain.handle(packet, chain.physics.t_s + 0.001)  # type: ignore[attr-defined, no-any-return]


def test_pwm_mode_drives_the_motor_by_goal_pwm_and_torque_on_in_position_mode_comes_back_within_a_turn() -> None:
    from motionkit.bus.dynamixel import protocol
    from motionkit.emulator.chain import ServoChain
    from motionkit.profiles import load_robot

    chain = ServoChain(load_robot(HEXAPOD))
    write = protocol.WRITE
    _chain_packet(chain, write, 5, (11).to_bytes(2, "little") + bytes([16]))  # Operating Mode: PWM
    _chain_packet(chain, write, 5, (TORQUE).to_bytes(2, "little") + b"\x01")
    _chain_packet(chain, write, 5, (100).to_bytes(2, "little") + (400).to_bytes(2, "little", signed=True))
    chain.sync(chain.physics.t_s + 3.0)  # 45 % duty: about 45 % of the no-load speed, for 3 s
    k = chain.by_id[5]
    assert 0.35 < chain.physics.velocity[k] / chain.physics.no_load[k] < 0.5
    chain.publish()
    turned = chain.registers[k].get("Present Position", signed=True)
    assert turned > 4096  # more than a turn from the centre: no position limit in PWM mode
    _chain_packet(chain, write, 5, (TORQUE).to_bytes(2, "little") + b"\x00")
    chain.sync(chain.physics.t_s + 2.0)  # coasts to a stop
    _chain_packet(chain, write, 5, (11).to_bytes(2, "little") + bytes([3]))  # back to position mode
    chain.publish()
    present = chain.registers[k].get("Present Position", signed=True)
    assert 0 <= present < 4096  # entering Position Control Mode: within one turn (e-manual)
    (status,) = _chain_packet(chain, write, 5, (GOAL).to_bytes(2, "little") + (4096).to_bytes(4, "little"))
    assert status.data[8] == 6  # type: ignore[attr-defined]  # Data Limit Error: beyond Max Position Limit
