"""One contract for every bus (SimBus; DynamixelBus through the real SDK to the emulator), the
faults each must report, and the servo model's step response."""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.bus.base import ServoBus, describe_hardware_error
from motionkit.bus.dynamixel import DynamixelBus
from motionkit.bus.physics import MOTORS, PWM_FULL, ServoPhysics
from motionkit.bus.sim import SimBus
from motionkit.emulator import Emulator
from motionkit.errors import BusError, CommError
from tests.paths import BIOLOID, HEXAPOD, ROOT


@contextmanager
def sim_bus(path: Path) -> Iterator[tuple[ServoBus, Callable[[float], None]]]:
    bus = SimBus(mk.load_robot(path))
    with bus:
        yield bus, bus.advance


@contextmanager
def emulated_bus(path: Path) -> Iterator[tuple[ServoBus, Callable[[float], None]]]:
    with Emulator(path) as emu, DynamixelBus(mk.load_robot(path), emu.port) as bus:
        yield bus, time.sleep


BUSES = [
    pytest.param(lambda: sim_bus(HEXAPOD), id="sim-hexapod"),
    pytest.param(lambda: emulated_bus(HEXAPOD), id="emulator-hexapod", marks=pytest.mark.realtime),
    pytest.param(lambda: emulated_bus(BIOLOID), id="emulator-bioloid-protocol1", marks=pytest.mark.realtime),
]


@pytest.mark.parametrize("make", BUSES)
def test_every_bus_keeps_the_contract(make: Callable[[], object]) -> None:
    with make() as (bus, wait):  # type: ignore[attr-defined]
        assert isinstance(bus, ServoBus)
        robot = bus.robot
        infos = bus.ping()
        assert [i.servo_id for i in infos] == [j.id for j in robot.joints]
        assert [i.model for i in infos] == [j.model.name for j in robot.joints]
        start = bus.read_state()
        assert start.positions_rad.shape == (len(robot.joints),) and start.hardware_errors == (0,) * len(robot.joints)
        bus.torque(True)
        goal = start.positions_rad.copy()
        goal[0] += np.radians(10.0)
        goal[1] -= np.radians(5.0)
        bus.write_goals(goal)
        for _ in range(60):  # the servo moves in its own time; poll, a bounded number of times
            wait(0.05)
            state = bus.read_state()
            if np.abs(state.positions_rad[:2] - goal[:2]).max() < np.radians(1.5):
                break
        assert np.abs(state.positions_rad[:2] - goal[:2]).max() < np.radians(1.5)
        assert np.abs(state.positions_rad[2:] - start.positions_rad[2:]).max() < np.radians(1.0)
        for _ in range(60):  # settled: a servo made limp while it still moves coasts on
            wait(0.05)
            before, state = state, bus.read_state()
            if np.abs(state.positions_rad[:2] - before.positions_rad[:2]).max() < np.radians(0.1):
                break
        outside = goal.copy()
        outside[0] = robot.joints[0].max_rad + 0.1
        with pytest.raises(BusError, match=f"joint {robot.joints[0].name}: goal .* is outside its limits; not sent"):
            bus.write_goals(outside)
        with pytest.raises(BusError, match="finite positions"):
            bus.write_goals(np.full(len(robot.joints), np.nan))
        bus.torque(False, [0])  # that joint limp, the others holding
        held = bus.read_state().positions_rad
        moved = held.copy()
        moved[0] -= np.radians(10.0)
        moved[1] += np.radians(5.0)
        bus.write_goals(moved)
        for _ in range(60):
            wait(0.05)
            state = bus.read_state()
            if abs(state.positions_rad[1] - moved[1]) < np.radians(1.5):
                break
        assert abs(state.positions_rad[1] - moved[1]) < np.radians(1.5)
        assert abs(state.positions_rad[0] - held[0]) < np.radians(1.0)  # limp: it did not follow
        bus.torque(False)


def test_simbus_step_response_matches_its_linear_model() -> None:
    # a 1 deg step on an XL430-W250: small enough that the PWM never saturates
    spec = MOTORS["XL430-W250"]
    rpt = 2 * np.pi / 4096
    physics = ServoPhysics(["XL430-W250"], np.array([rpt]), np.array([0.0]))
    physics.coulomb[:] = 0.0  # linear: no Coulomb friction
    physics.torque_on[:] = True
    step = np.radians(1.0)
    physics.goal[:] = step
    times, angles = [], []
    for _ in range(400):
        physics.step()
        times.append(physics.t_s)
        angles.append(physics.position[0])
    assert np.abs(physics.kpp[0] * step / rpt) < PWM_FULL  # the controller stayed linear
    # theta'' + c theta' + k theta = k * step, from the same parameters
    kpp, kpd = spec.gains[0] / 128, spec.gains[2] / 16
    k = spec.stall_torque_nm * kpp / (PWM_FULL * rpt * spec.inertia_kg_m2)
    c = (
        spec.stall_torque_nm * (kpd / (PWM_FULL * rpt * 1e3) + 1 / spec.no_load_speed_rad_s) + spec.viscous_nm_s
    ) / spec.inertia_kg_m2
    poles = np.roots([1.0, c, k])
    t = np.array(times)
    a, b = poles
    linear = step * (1 + (b * np.exp(a * t) - a * np.exp(b * t)) / (a - b)).real
    assert np.abs(np.array(angles) - linear).max() < 0.03 * step
    # and the dominant time constant, read off the simulation, is the model's
    tau = -1 / max(poles.real)
    t63 = t[np.argmax(np.array(angles) >= (1 - np.exp(-1)) * step)]
    assert t63 == pytest.approx(tau, rel=0.25)


def test_simbus_runs_faster_than_real_time_and_reports_injected_errors() -> None:
    bus = SimBus(mk.load_robot(HEXAPOD))
    with bus:
        bus.torque(True)
        bus.advance(2.0)
        assert bus.read_state().t_s == pytest.approx(2.0)
        bus.raise_hardware_error("femur_lf", 0x20)
        state = bus.read_state()
        assert state.hardware_errors[1] == 0x20
        goals = state.positions_rad.copy()
        goals[:2] += 0.1
        bus.write_goals(goals)  # accepted: a servo in shutdown ignores its goal, the others move
        bus.advance(1.0)
        after = bus.read_state().positions_rad
        assert after[0] == pytest.approx(goals[0], abs=0.02) and after[1] == pytest.approx(
            state.positions_rad[1], abs=0.02
        )
    assert "reboot clears it" in describe_hardware_error(0x24) and "overheating" in describe_hardware_error(0x24)
    with pytest.raises(BusError, match="not open"):
        bus.read_state()


@pytest.mark.realtime
def test_a_silent_servo_fails_the_open_with_its_id_and_the_attempts() -> None:
    with Emulator(HEXAPOD, extra=["--silence", "7"]) as emu:
        with pytest.raises(CommError, match="id 7: ping failed after 3 attempt\\(s\\).*try `motionkit scan`") as caught:
            DynamixelBus(mk.load_robot(HEXAPOD), emu.port).__enter__()
        assert (caught.value.servo_id, caught.value.attempts, caught.value.instruction) == (7, 3, "ping")


@pytest.mark.realtime
def test_dropped_replies_are_retried_then_reported(tmp_path: Path) -> None:
    trace = tmp_path / "trace.jsonl"
    with Emulator(HEXAPOD, trace=trace, extra=["--drop", "1.0"]) as emu:
        with pytest.raises(CommError, match="id 1: ping failed after 3 attempt") as caught:
            DynamixelBus(mk.load_robot(HEXAPOD), emu.port).__enter__()
        assert caught.value.attempts == 3
    pings = [json.loads(line) for line in trace.read_text(encoding="utf-8").splitlines()]
    assert [p["instruction"] for p in pings] == ["ping"] * 3  # three tries went out, no more


@pytest.mark.realtime
def test_corrupt_replies_are_reported_as_such() -> None:
    corrupt = pytest.raises(CommError, match="after 3 attempt\\(s\\): \\[TxRxResult\\] Incorrect status packet")
    with Emulator(HEXAPOD, extra=["--corrupt", "1.0"]) as emu, corrupt:
        DynamixelBus(mk.load_robot(HEXAPOD), emu.port).__enter__()


@pytest.mark.realtime
def test_a_hardware_error_shows_in_the_state_and_in_words() -> None:
    with (
        Emulator(HEXAPOD, extra=["--hardware-error", "5:0x20@0"]) as emu,
        DynamixelBus(mk.load_robot(HEXAPOD), emu.port) as bus,
    ):
        state = bus.read_state()
        assert state.hardware_errors[4] == 0x20 and sum(state.hardware_errors) == 0x20
        assert describe_hardware_error(state.hardware_errors[4]).startswith("overload error")


@pytest.mark.realtime
def test_a_wrong_model_is_refused_at_open(tmp_path: Path) -> None:
    wrong = tmp_path / "robot.toml"
    wrong.write_text(
        HEXAPOD.read_text(encoding="utf-8").replace('model = "XL430-W250"', 'model = "XM430-W350"', 5), encoding="utf-8"
    )
    refused = pytest.raises(BusError, match="joint coxa_lf: id 1 answered as XL430-W250, robot.toml says XM430-W350")
    with Emulator(HEXAPOD) as emu, refused:
        DynamixelBus(mk.load_robot(wrong), emu.port).__enter__()


@pytest.mark.realtime
def test_limits_beyond_the_servos_own_are_refused(tmp_path: Path) -> None:
    with Emulator(HEXAPOD) as emu:
        from dynamixel_sdk import PacketHandler, PortHandler

        port = PortHandler(emu.port)
        port.openPort()
        PacketHandler(2.0).write4ByteTxRx(port, 1, 48, 2300)  # Max Position Limit of coxa_lf
        port.closePort()
        with pytest.raises(
            BusError, match="joint coxa_lf: max_deg 60.0 is tick 2731, outside the servo's own position limits 0..2300"
        ):
            DynamixelBus(mk.load_robot(HEXAPOD), emu.port).__enter__()


@pytest.mark.realtime
def test_a_second_bus_on_the_same_port_is_told_it_is_busy() -> None:
    robot = mk.load_robot(HEXAPOD)
    with Emulator(HEXAPOD) as emu, DynamixelBus(robot, emu.port) as first:
        assert first.notes == ["set Return Delay Time to 0 us on 18 servo(s)"]
        with pytest.raises(BusError, match="port busy: another program \\(another motionkit\\?\\) has .* open"):
            DynamixelBus(robot, emu.port).__enter__()


@pytest.mark.realtime
def test_old_firmware_without_fast_sync_read_falls_back_to_sync_read(tmp_path: Path) -> None:
    trace = tmp_path / "trace.jsonl"
    with (
        Emulator(HEXAPOD, trace=trace, extra=["--firmware", "44"]) as emu,
        DynamixelBus(mk.load_robot(HEXAPOD), emu.port) as bus,
    ):
        assert not bus.fast_read
        assert any("firmware v44, without Fast Sync Read" in n for n in bus.notes)
        state = bus.read_state()
        assert state.positions_rad.shape == (18,)
    kinds = [json.loads(line)["instruction"] for line in trace.read_text(encoding="utf-8").splitlines()]
    assert "sync_read" in kinds and "fast_sync_read" not in kinds


@pytest.mark.realtime
def test_return_delay_time_is_honoured_and_set_to_zero_at_open(tmp_path: Path) -> None:
    trace = tmp_path / "trace.jsonl"
    with Emulator(HEXAPOD, trace=trace) as emu, DynamixelBus(mk.load_robot(HEXAPOD), emu.port) as bus:
        bus.read_state()
    records = [json.loads(line) for line in trace.read_text(encoding="utf-8").splitlines()]
    first_ping = next(r for r in records if r["instruction"] == "ping")
    assert first_ping["replies"][0]["after_us"] == 500.0  # the default: 250 x 2 us
    last = [r for r in records if r["instruction"] == "fast_sync_read"][-1]
    assert last["replies"][0]["after_us"] == 0.0  # after open set it to 0


@pytest.mark.realtime
def test_a_late_answer_is_never_taken_for_the_answer_to_a_later_read() -> None:
    # Protocol 2.0 status packets carry no sequence number: a reply that comes after the host gave
    # up on it (a stalled servo, or an emulator on a stalled machine) looks like the answer to the
    # host's next read of that servo. Registers with different values show any mix-up.
    pan_tilt = ROOT / "profiles" / "pan-tilt" / "robot.toml"
    robot = mk.load_robot(pan_tilt)
    truth = {"Max Position Limit": 4095, "Min Position Limit": 0, "Firmware Version": 52, "Return Delay Time": 0}
    with (
        Emulator(pan_tilt, extra=["--late", "0.15", "--late-ms", "45", "--seed", "3"]) as emu,
        DynamixelBus(robot, emu.port, retries=8) as bus,  # many late answers, never eight in a row
    ):
        got = [
            (name, bus.read_register(joint.name, name)) for _ in range(6) for joint in robot.joints for name in truth
        ]
    assert got == [(name, value) for _ in range(6) for _ in robot.joints for name, value in truth.items()]


@pytest.mark.realtime
def test_state_reads_asked_ahead_are_collected_in_the_order_asked() -> None:
    robot = mk.load_robot(HEXAPOD)
    with Emulator(HEXAPOD) as emu, DynamixelBus(robot, emu.port) as bus:
        held = bus.read_state().positions_rad
        bus.torque(True)
        bus.request_state(velocities=True)
        bus.write_goals(held)  # takes the first answer off the line before it sends
        bus.request_state(velocities=False)  # a second read on the line, the first not yet parsed
        first, second = bus.collect_state(), bus.collect_state()
        with pytest.raises(BusError, match="collect_state without request_state"):
            bus.collect_state()
    assert np.all(np.isfinite(first.velocities_rad_s)) and np.all(np.isnan(second.velocities_rad_s))
    tick = robot.joints[0].model.rad_per_tick
    assert np.allclose(first.positions_rad, held, atol=2 * tick) and np.allclose(
        second.positions_rad, held, atol=2 * tick
    )


def test_an_sdk_other_than_4_is_refused_in_words() -> None:
    from motionkit.bus.dynamixel.port import require_sdk

    require_sdk("4.1.0")
    with pytest.raises(BusError, match=r"motionkit needs dynamixel-sdk 4.x, and 3.7.31 is installed: pip install"):
        require_sdk("3.7.31")
    with pytest.raises(BusError, match=r"and 5.0.0 is installed"):
        require_sdk("5.0.0")


def test_a_port_waits_by_its_own_latency_timer_and_leaves_the_sdks_global_alone(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Opening a bus set the SDK's module-wide LATENCY_TIMER (every other port in the process
    changed with it); each port now holds its own, from the environment or the SDK's default."""
    from dynamixel_sdk import port_handler

    from motionkit.bus.dynamixel.port import configured_latency_ms, sdk_port

    monkeypatch.setattr(port_handler, "LATENCY_TIMER", 16)
    monkeypatch.setenv("MOTIONKIT_LATENCY_TIMER_MS", "40")
    port = sdk_port("/dev/null")  # not opened: the wait is arithmetic
    port.tx_time_per_byte = 0.01
    port.setPacketTimeout(100)
    assert port.latency_timer_ms == 40.0 and port.packet_timeout == pytest.approx(100 * 0.01 + 2 * 40 + 2)
    assert port_handler.LATENCY_TIMER == 16  # the SDK's own, untouched
    monkeypatch.delenv("MOTIONKIT_LATENCY_TIMER_MS")
    assert configured_latency_ms() == 16.0
    monkeypatch.setenv("MOTIONKIT_LATENCY_TIMER_MS", "fast")
    with pytest.raises(BusError, match="MOTIONKIT_LATENCY_TIMER_MS must be a whole number of milliseconds"):
        sdk_port("/dev/null")


@pytest.mark.realtime
def test_opening_a_bus_on_the_emulator_keeps_the_sdks_latency_timer(monkeypatch: pytest.MonkeyPatch) -> None:
    from dynamixel_sdk import port_handler

    monkeypatch.setattr(port_handler, "LATENCY_TIMER", 16)
    with Emulator(HEXAPOD) as emu, DynamixelBus(mk.load_robot(HEXAPOD), emu.port) as bus:
        bus.read_state()
        assert bus.port.latency_timer_ms == 100.0  # the suite's, from the environment
    assert port_handler.LATENCY_TIMER == 16
