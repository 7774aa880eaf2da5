"""Each servo model emulated as itself (issue 22, items 3 and 8): its control table, ranges,
resolution and speed unit from the same data the bus uses, a motion played per model family,
what its Present Load says, and which hardware errors its Shutdown register lets drop torque.
Judged by what crossed the wire (the emulator's trace) and what the servos answered."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.bus.dynamixel import DynamixelBus, wire
from motionkit.bus.dynamixel.protocol import WRITE
from motionkit.emulator import Emulator
from motionkit.emulator.chain import ServoChain
from motionkit.emulator.faults import Faults
from motionkit.servo_models import catalogue, lookup
from tests.judge import goal_writes, judge
from tests.registers import AX
from tests.test_by_name import write_motion

FAMILIES = {
    # Protocol 1.0: the MX series in its 1.0 firmware beside the AX series, on one chain
    "protocol-1": (1, ["MX-28-P1", "MX-64-P1", "MX-106-P1", "AX-12A", "AX-18A"]),
    # Protocol 2.0: the X series and the MX series in its 2.0 firmware
    "protocol-2": (2, ["XL430-W250", "XM430-W350", "XL330-M288", "MX-28", "MX-64", "MX-106"]),
}


def write(chain: ServoChain, servo_id: int, name: str, value: int, t_s: float = 0.0) -> None:
    """A Write instruction on the wire, as the host sends it: ``name`` of servo ``servo_id``."""
    regs = chain.registers[chain.by_id[servo_id]]
    address, size = regs.field(name)
    head = address.to_bytes(2, "little") if chain.protocol == 2 else bytes([address])
    packet = wire.Packet(chain.protocol, servo_id, WRITE, head + value.to_bytes(size, "little"))
    assert chain.handle(packet, t_s), "the servo answers a write"


def write_robot(folder: Path, protocol: int, models: list[str], span_deg: float = 60.0) -> Path:
    lines = ["[robot]", 'name = "models"', "", "[bus]", f"protocol = {protocol}", "baud = 1000000"]
    for k, model in enumerate(models):
        lines += [
            "",
            "[[joint]]",
            f'name = "j{k + 1}"',
            f"id = {k + 1}",
            f'model = "{model}"',
            f"min_deg = {-span_deg}",
            f"max_deg = {span_deg}",
            "max_velocity_deg_s = 120",
            "max_acceleration_deg_s2 = 600",
        ]
    path = folder / "robot.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.mark.realtime
@pytest.mark.parametrize("family", FAMILIES, ids=FAMILIES.keys())
def test_every_model_family_plays_a_motion_on_the_emulated_chain(tmp_path: Path, family: str) -> None:
    """Every joint goes to +40 deg and back: each servo is sent its own model's ticks (an
    MX-28 in Protocol 1.0 firmware gets 2503 for +40 deg, where an AX-12A gets 649), takes
    them, and is measured there."""
    protocol, models = FAMILIES[family]
    robot_path = write_robot(tmp_path, protocol, models)
    robot = mk.load_robot(robot_path)
    names = list(robot.names)
    motion = write_motion(tmp_path, robot_path, names, [[0.0] * len(names), [40.0] * len(names), [0.0] * len(names)])
    trace, log = tmp_path / "trace.jsonl", tmp_path / "log.csv"
    command = [sys.executable, "-m", "motionkit", "play", str(motion), "--rate", "100", "--trace", str(trace)]
    command += ["--log", str(log)]
    if protocol == 1:
        command += ["--rate", "50"]  # each servo is read by itself in Protocol 1.0
    done = subprocess.run(command, capture_output=True, text=True, timeout=180, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    assert judge(trace, log, robot) > 0
    goals = goal_writes(trace, robot)
    for joint in robot.joints:
        ticks = np.array([g["values"][str(joint.id)] for g in goals])  # type: ignore[index]
        assert ticks.max() == joint.to_ticks(np.radians(40.0)), joint.model.name
        assert ticks.max() == joint.model.zero_tick + round(40.0 / joint.model.deg_per_tick)
    rows = [r.split(",") for r in log.read_text(encoding="utf-8").splitlines() if r and not r.startswith("#")]
    header, values = rows[0], np.array([[float(c) for c in r] for r in rows[1:] if len(r) == len(rows[0])])
    for name, model in zip(names, models, strict=True):
        measured = values[:, header.index(f"{name}_meas_deg")]
        assert measured.max() == pytest.approx(40.0, abs=3.0), model  # the servo got there
        assert abs(measured[-1]) <= 3.0, model  # and came back


def test_each_protocol_1_model_has_its_own_table_ranges_and_units() -> None:
    """From the e-manual's Protocol 1.0 pages: an MX keeps PID gains where the AX has compliance,
    its angle limits span 4096 ticks, and its speed unit is 0.114 rev/min (the AX's 0.111)."""
    mx, ax = lookup("MX-28-P1"), lookup("AX-12A")
    assert mx.control_table["P Gain"] == (28, 1) and "CW Compliance Slope" not in mx.control_table
    assert ax.control_table["CW Compliance Slope"] == (28, 1) and "P Gain" not in ax.control_table
    assert "Goal Torque" in lookup("MX-64-P1").control_table and "Goal Torque" not in mx.control_table
    assert mx.speed_unit_rad_s == pytest.approx(0.114 * 2 * np.pi / 60)
    assert ax.speed_unit_rad_s == pytest.approx(0.111 * 2 * np.pi / 60)
    assert lookup("XL430-W250").speed_unit_rad_s == pytest.approx(0.229 * 2 * np.pi / 60, rel=1e-3)


@pytest.mark.realtime
def test_the_emulated_mx_in_protocol_1_takes_goals_across_its_whole_turn(tmp_path: Path) -> None:
    """Through the real SDK: the MX-28's CCW Angle Limit reads 4095 (an AX's 1023), a goal of
    4000 is taken by the MX and refused by the AX (beyond its Angle Limit)."""
    from dynamixel_sdk import PacketHandler, PortHandler

    robot = mk.load_robot(write_robot(tmp_path, 1, ["MX-28-P1", "AX-12A"], span_deg=100.0))
    with Emulator(robot.path) as emu:
        port = PortHandler(emu.port)
        assert port.openPort() and port.setBaudRate(1_000_000)
        handler = PacketHandler(1.0)
        try:
            limit, torque, goal = AX["CCW Angle Limit"], AX["Torque Enable"], AX["Goal Position"]  # the MX's too
            limit_mx, result, _ = handler.read2ByteTxRx(port, 1, limit)
            limit_ax, _, _ = handler.read2ByteTxRx(port, 2, limit)
            assert result == 0 and (limit_mx, limit_ax) == (4095, 1023)
            assert handler.write1ByteTxRx(port, 1, torque, 1)[0:2] == (0, 0)
            assert handler.write1ByteTxRx(port, 2, torque, 1)[0:2] == (0, 0)
            _, error_mx = handler.write2ByteTxRx(port, 1, goal, 4000)
            _, error_ax = handler.write2ByteTxRx(port, 2, goal, 4000)
            assert error_mx == 0
            assert error_ax & 0x08  # Range Error (P1_RANGE_BIT): 4000 is beyond 0..1023
            gain, _, _ = handler.read1ByteTxRx(port, 1, 28)
            assert gain == 32  # the MX-28's default P Gain
        finally:
            port.closePort()


def test_an_ax_reports_its_load_while_it_accelerates(tmp_path: Path) -> None:
    """Present Load is magnitude in about 0.1 % of the stall torque with bit 10 for clockwise: it
    was always 0 on the emulated AX-12A."""
    robot = mk.load_robot(write_robot(tmp_path, 1, ["AX-12A"], span_deg=100.0))
    chain = ServoChain(robot)
    regs = chain.registers[0]
    write(chain, 1, "Torque Enable", 1)
    write(chain, 1, "Goal Position", int(robot.joints[0].to_ticks(np.radians(-60.0))))
    chain.sync(0.02)
    chain.publish()
    load = regs.get("Present Load")
    assert load & 0x400  # pushing clockwise (towards -60 deg)
    assert 300 <= load & 0x3FF <= 1023  # hard: a step of 60 deg at full torque
    chain.sync(2.0)
    chain.published = False
    chain.publish()
    assert regs.get("Present Load") & 0x3FF <= 50  # at rest on the goal, almost nothing


@pytest.mark.parametrize("protocol,model", [(2, "XL430-W250"), (1, "AX-12A")])
def test_only_the_errors_the_shutdown_register_names_drop_torque(tmp_path: Path, protocol: int, model: str) -> None:
    """The default Shutdown (X: 52, AX: 36) holds overload (0x20) but not the input voltage
    error (0x01): a voltage error keeps the servo driving, an overload drops its torque."""
    robot = mk.load_robot(write_robot(tmp_path, protocol, [model, model]))
    faults = Faults(hardware_errors=((1, 0x01, 0.1), (2, 0x20, 0.1)))
    chain = ServoChain(robot, faults=faults)
    for joint in robot.joints:
        write(chain, joint.id, "Torque Enable", 1)
    chain.sync(0.2)
    assert chain.physics.torque_on.tolist() == [True, False]
    assert [regs.get("Torque Enable") for regs in chain.registers] == [1, 0]
    if protocol == 2:  # the X series: Hardware Error Status holds what shut it down
        assert [regs.get("Hardware Error Status") for regs in chain.registers] == [0, 0x20]
    else:  # Protocol 1.0: every status packet carries the servo's errors
        assert chain.alarms == [0x01, 0x20]


def test_a_robot_file_refuses_what_the_bus_cannot_drive(tmp_path: Path) -> None:
    for protocol, model, message in (
        (2, "H54-100-S500-RA", r"H54-100-S500-RA is not supported: motionkit drives the X series"),
        (2, "XL320", r"XL320 is not supported"),
        (1, "XL430-W250", r"XL430-W250 is driven in Protocol 2.0, but \[bus\] protocol is 1"),
        (1, "MX-28", r"an MX servo in Protocol 1.0 firmware is model MX-28-P1"),
    ):
        with pytest.raises(mk.ProfileError, match=message):
            mk.load_robot(write_robot(tmp_path, protocol, [model]))


def test_every_model_a_robot_may_name_has_an_emulation_of_its_own(tmp_path: Path) -> None:
    """Every model motionkit accepts builds an emulated servo from its own table: the Model
    Number it answers a ping with is its own, Present Position spans its own ticks."""
    accepted = [m for m in catalogue().values() if m.family]
    assert {m.family for m in accepted} == {"X", "MX", "AX"}
    for model in accepted:
        robot = mk.load_robot(write_robot(tmp_path, model.protocol, [model.name]))
        chain = ServoChain(robot)
        regs = chain.registers[0]
        assert regs.get("Model Number") == model.model_number, model.name
        chain.publish()
        assert regs.get("Present Position") == model.zero_tick, model.name


@pytest.mark.realtime
def test_a_bus_of_mixed_protocol_1_models_reads_each_in_its_own_units(tmp_path: Path) -> None:
    """The state read turns each servo's Present Speed into rad/s by its own unit."""
    robot = mk.load_robot(write_robot(tmp_path, 1, ["MX-28-P1", "AX-12A"], span_deg=100.0))
    with Emulator(robot.path) as emu, DynamixelBus(robot, emu.port) as bus:
        bus.torque(True)
        bus.write_goals(np.radians([80.0, 80.0]))
        speeds = []
        for _ in range(40):
            state = bus.read_state()
            speeds.append(state.velocities_rad_s)
            time.sleep(0.01)
        fastest = np.abs(np.array(speeds)).max(axis=0)
    # both near their no-load speeds (55 and 59 rev/min, less friction), each read in its unit
    assert np.degrees(fastest[0]) == pytest.approx(55 * 6, rel=0.25)
    assert np.degrees(fastest[1]) == pytest.approx(59 * 6, rel=0.25)


# ------------------------------------------------------------ Protocol 1.0 reads, shared out
@pytest.mark.realtime
def test_a_protocol_1_chain_is_read_a_share_a_cycle_round_robin() -> None:
    """18 AX-12As, each read by itself: a pipelined read reads as many as fit in the bus's
    budget, carrying on where the last one stopped, and says which are fresh; the first reads
    them all. A full read_state is still every servo."""
    from tests.paths import BIOLOID

    robot = mk.load_robot(BIOLOID)
    with Emulator(robot.path) as emu, DynamixelBus(robot, emu.port) as bus:
        bus.read_budget_s = 0.002
        seen = np.zeros(len(robot.joints), dtype=int)
        first = None
        for k in range(40):
            bus.request_state(velocities=False)
            state = bus.collect_state()
            if k == 0:
                first = state.fresh
                continue
            assert state.fresh is not None and 1 <= state.fresh.sum() < len(robot.joints)
            seen += state.fresh
        assert first is None  # the first share is every servo
        assert seen.min() >= 1 and seen.max() - seen.min() <= 1  # round robin: each as often as the others
        assert bus.read_state().fresh is None


def test_a_servo_that_lags_is_caught_though_it_is_read_one_cycle_in_six() -> None:
    """The tracking check keeps each joint's error from its last reading: a servo seen lagging
    40 deg in every sixth reading (read a share at a time) still ends the session in a fault."""
    from motionkit.bus.base import BusState
    from motionkit.moves import JointState, MoveGenerator
    from motionkit.player import Session, StopRequest
    from motionkit.timeline import Timeline
    from tests.paths import BIOLOID

    robot = mk.load_robot(BIOLOID)
    limits = robot.limits()
    count = len(robot.joints)
    session = Session(
        Timeline(MoveGenerator(limits), JointState.at_rest(np.zeros(count))),
        limits,
        StopRequest(),
        np.radians(25.0),
        0.25,
    )
    goal = np.zeros(count)
    measured = np.zeros(count)
    measured[4] = np.radians(40.0)
    for k in range(100):  # 100 readings at 100 Hz: 1 s
        fresh = np.zeros(count, dtype=bool)
        fresh[[(3 * k + i) % count for i in range(3)]] = True
        session.take(BusState(0.0, measured, np.zeros(count), (0,) * count, fresh), goal, k * 0.01)
        if session.outcome == "fault":
            break
    assert session.outcome == "fault" and "joint" in session.message and robot.names[4] in session.message
    assert session.tracking.reads.min() >= 1  # every joint was read, a share at a time
