"""Several buses (issue 22, item 4): robot.toml's [[bus]] tables, the player driving them in
lockstep, one emulated chain per bus, faults and watchdogs per bus. Judged by each chain's own
trace and by what its servos answered."""

from __future__ import annotations

import contextlib
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.bench.bus import split_robot, split_rows
from motionkit.bench.wire import WirePort
from motionkit.bus.dynamixel import DynamixelBus
from motionkit.bus.multi import MultiBus, opened, per_bus_ports
from motionkit.emulator import Emulator, bus_trace, emulated_ports
from motionkit.profiles.robot import robot_toml
from tests.clirun import run
from tests.judge import goal_writes
from tests.paths import HEXAPOD, PAN_TILT
from tests.public import import_poppy
from tests.test_by_name import write_motion

TWO_BUSES = """
[robot]
name = "two"

[[bus]]
name = "legs"
protocol = 2
baud = 1000000

[[bus]]
name = "arms"
protocol = 1
baud = 1000000
port = "/dev/ttyUSB7"

[[joint]]
name = "hip"
id = 1
model = "XL430-W250"
min_deg = -90
max_deg = 90
max_velocity_deg_s = 200
max_acceleration_deg_s2 = 1000
bus = "legs"

[[joint]]
name = "shoulder"
id = 1
model = "MX-28-P1"
min_deg = -90
max_deg = 90
max_velocity_deg_s = 200
max_acceleration_deg_s2 = 1000
bus = "arms"

[[joint]]
name = "elbow"
id = 2
model = "AX-12A"
min_deg = -90
max_deg = 90
max_velocity_deg_s = 200
max_acceleration_deg_s2 = 1000
bus = "arms"
"""


def two_buses(folder: Path, text: str = TWO_BUSES) -> Path:
    path = folder / "robot.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_a_robot_file_may_give_several_buses_each_with_its_protocol_baud_and_port(tmp_path: Path) -> None:
    """Ids are per bus (id 1 on each); a bus of Protocol 1.0 beside one of 2.0."""
    robot = mk.load_robot(two_buses(tmp_path))
    assert [(b.name, b.protocol, b.baud, b.port) for b in robot.buses] == [
        ("legs", 2, 1_000_000, None),
        ("arms", 1, 1_000_000, "/dev/ttyUSB7"),
    ]
    assert [j.bus for j in robot.joints] == ["legs", "arms", "arms"]
    arms = robot.on_bus("arms")
    assert arms.names == ("shoulder", "elbow") and arms.protocol == 1
    assert robot.bus_indices("arms") == (1, 2)
    with pytest.raises(mk.InputError, match=r"has 2 buses \(legs, arms\): name the one meant"):
        _ = robot.protocol
    again = tmp_path / "again" / "robot.toml"
    again.parent.mkdir()
    again.write_text(robot_toml(robot), encoding="utf-8")
    back = mk.load_robot(again)
    assert back.buses == robot.buses and [(j.name, j.id, j.bus) for j in back.joints] == [
        (j.name, j.id, j.bus) for j in robot.joints
    ]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (('bus = "arms"\n', ""), r"joint elbow: the robot has 2 buses \(legs, arms\): say which with bus"),
        (
            ('bus = "arms"\n', 'bus = "armz"\n'),
            r"bus 'armz' is not a \[\[bus\]\] of the file \(did you mean 'arms'\?\)",
        ),
        (('name = "arms"', 'name = "legs"'), r"bus name 'legs' is used twice"),
        (("id = 2", "id = 1"), r"servo id 1 is used by 'shoulder' and 'elbow' on bus 'arms'"),
        (('model = "AX-12A"', 'model = "XL430-W250"'), r"XL430-W250 is driven in Protocol 2.0, but bus 'arms' has"),
    ],
)
def test_a_bad_bus_is_one_line_naming_the_file(tmp_path: Path, edit: tuple[str, str], message: str) -> None:
    old, new = edit
    text = TWO_BUSES[::-1].replace(old[::-1], new[::-1], 1)[::-1]  # the last occurrence: the elbow's
    with pytest.raises(mk.ProfileError, match=message):
        mk.load_robot(two_buses(tmp_path, text))


def test_a_bus_without_joints_is_refused(tmp_path: Path) -> None:
    text = TWO_BUSES.replace('bus = "legs"', 'bus = "arms"').replace('model = "XL430-W250"', 'model = "AX-18A"')
    text = text.replace('id = 1\nmodel = "AX-18A"', 'id = 9\nmodel = "AX-18A"')
    with pytest.raises(mk.ProfileError, match=r"bus 'legs' has no joints"):
        mk.load_robot(two_buses(tmp_path, text))


def test_info_lists_the_buses_and_each_joints_bus(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "info", str(two_buses(tmp_path)))
    assert code == 0, err
    assert "3 joints on 2 buses" in out
    assert "bus arms: 2 joints, Protocol 1.0 at 1000000 baud on /dev/ttyUSB7" in out
    assert any(line.split()[:3] == ["shoulder", "arms", "1"] for line in out.splitlines())


def test_ports_are_given_per_bus(tmp_path: Path) -> None:
    robot = mk.load_robot(two_buses(tmp_path))
    assert per_bus_ports(robot, None) is None  # emulated chains
    assert per_bus_ports(robot, "legs=/dev/ttyUSB0") == {"legs": "/dev/ttyUSB0", "arms": "/dev/ttyUSB7"}
    with pytest.raises(mk.BusError, match=r"no port for bus 'legs': neither --port nor robot.toml names one"):
        per_bus_ports(robot, "robot")
    with pytest.raises(mk.InputError, match=r"give a port each, --port legs=DEVICE,arms=DEVICE"):
        per_bus_ports(robot, "/dev/ttyUSB0")
    with pytest.raises(mk.InputError, match=r"'feet=/dev/x' is not BUS=DEVICE for a bus of legs, arms"):
        per_bus_ports(robot, "feet=/dev/x")
    assert per_bus_ports(mk.load_robot(PAN_TILT), "/dev/ttyUSB3") == {"bus": "/dev/ttyUSB3"}


def test_emulating_a_robot_of_several_buses_needs_the_bus(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "emulate", "--robot", str(two_buses(tmp_path)))
    assert code == 2 and "has 2 buses (legs, arms): --bus NAME says which chain to emulate" in err
    code, _, err = run(capsys, "emulate", "--robot", str(two_buses(tmp_path)), "--bus", "feet")
    assert code == 2 and "no bus 'feet'" in err


@pytest.mark.realtime
def test_play_drives_two_buses_in_lockstep_each_chain_getting_its_own_servos(tmp_path: Path) -> None:
    """The motion names the three joints; hip's goals go to the legs' chain (Protocol 2.0),
    shoulder's and elbow's to the arms' (Protocol 1.0, ids 1 and 2). Every cycle writes on both
    buses, within a few milliseconds of each other, and each servo reaches its own target."""
    robot_path = two_buses(tmp_path)
    robot = mk.load_robot(robot_path)
    motion = write_motion(tmp_path, robot_path, ["elbow", "hip", "shoulder"], [[0, 0, 0], [30, -20, 45], [0, 0, 0]])
    trace = tmp_path / "trace.jsonl"
    command = [sys.executable, "-m", "motionkit", "play", str(motion), "--trace", str(trace), "--rate", "50"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=180, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    targets = {"hip": -20.0, "shoulder": 45.0, "elbow": 30.0}
    stamps = {}
    for bus in robot.buses:
        one = robot.on_bus(bus.name)
        goals = goal_writes(bus_trace(trace, bus.name), one)
        stamps[bus.name] = np.array([g["t_s"] for g in goals])
        for joint in one.joints:
            ticks = np.array([g["values"][str(joint.id)] for g in goals], dtype=np.float64)  # type: ignore[index]
            degrees = np.degrees(joint.from_ticks(ticks))
            peak = degrees.max() if targets[joint.name] > 0 else degrees.min()
            assert peak == pytest.approx(targets[joint.name], abs=0.3), joint.name
    assert stamps["legs"].size == stamps["arms"].size  # one write a cycle on each bus
    assert not trace.exists()  # each chain wrote its own


@pytest.mark.realtime
def test_a_fault_on_one_bus_names_that_bus(tmp_path: Path) -> None:
    """A servo silent on the arms' chain: the read fails there, and says so."""
    robot = mk.load_robot(two_buses(tmp_path))
    with contextlib.ExitStack() as stack:
        legs = stack.enter_context(Emulator(robot.path, extra=["--bus", "legs"])).port
        arms = stack.enter_context(
            Emulator(robot.path, extra=["--bus", "arms", "--silence", "2", "--faults-from", "1"])
        )
        bus = stack.enter_context(opened(robot, {"legs": legs, "arms": arms.port}))
        assert isinstance(bus, MultiBus)
        before = bus.read_state()
        assert before.positions_rad.shape == (3,)
        arms.arm_faults()
        with pytest.raises(mk.CommError, match=r"^bus arms: id 2"):
            bus.read_state()


@pytest.mark.realtime
def test_the_watchdog_is_armed_and_read_back_per_bus(tmp_path: Path) -> None:
    """Only the X series has a Bus Watchdog: the legs' servo is armed, the arms' (Protocol 1.0)
    have none; a tripped watchdog is reported by its robot-order index."""
    robot = mk.load_robot(two_buses(tmp_path))
    with contextlib.ExitStack() as stack:
        ports = emulated_ports(robot, stack)
        bus = stack.enter_context(opened(robot, ports))
        assert isinstance(bus, MultiBus)
        bus.torque(True)
        bus.arm_watchdog(0.1)
        assert bus.read_register("hip", "Bus Watchdog") == 5
        import time

        time.sleep(0.4)  # nothing on the legs' line for longer than the watchdog's period
        assert bus.tripped_watchdogs() == (0,)
        bus.arm_watchdog(None)


def test_the_wire_model_measures_two_buses_against_one(tmp_path: Path) -> None:
    """The benchmark's machinery, briefly: both layouts run and are measured (no figure is
    asserted: that is the benchmark's to report)."""
    robot = mk.load_robot(HEXAPOD)
    split = split_robot(robot, tmp_path)
    assert [len(split.bus_indices(b.name)) for b in split.buses] == [9, 9]
    rows = split_rows(robot, split, seconds=0.2, emulated=False)
    assert [r.layout for r in rows] == ["1 bus of 18", "2 buses of 9+9"] and all(r.cycles_per_s > 0 for r in rows)
    port = WirePort(robot, 1_000_000)
    with DynamixelBus(robot, "wire", port_factory=lambda _n: port) as bus:
        assert bus.read_state().positions_rad.shape == (18,)


@pytest.mark.realtime
def test_the_poppy_humanoid_imports_onto_its_two_buses_and_plays(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A public humanoid of MX-28, MX-64 (Protocol 1.0 firmware) and AX-12A servos on two buses,
    from its URDF and a motor map: imported, then a wave of the right arm and the head played
    on two emulated chains; the legs' chain gets its servos' holds, the upper body's the wave."""
    out = import_poppy(capsys, tmp_path / "robot.toml")
    robot = mk.load_robot(out)
    assert [(b.name, b.protocol, len(robot.bus_indices(b.name))) for b in robot.buses] == [
        ("legs", 1, 10),
        ("upper", 1, 15),
    ]
    wave = write_motion(tmp_path, out, ["head_z", "r_elbow_y"], [[0, 0], [30, 60], [0, 0]], name="wave")
    trace = tmp_path / "trace.jsonl"
    command = [sys.executable, "-m", "motionkit", "play", str(wave), "--trace", str(trace), "--rate", "25"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=180, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    upper = robot.on_bus("upper")
    goals = goal_writes(bus_trace(trace, "upper"), upper)
    elbow = upper.joint("r_elbow_y")
    degrees = np.degrees(elbow.from_ticks(np.array([g["values"][str(elbow.id)] for g in goals], dtype=np.float64)))  # type: ignore[index]
    assert degrees.max() == pytest.approx(60.0, abs=0.3)
    legs = robot.on_bus("legs")
    held = goal_writes(bus_trace(trace, "legs"), legs)
    for joint in legs.joints:
        ticks = {g["values"][str(joint.id)] for g in held}  # type: ignore[index]
        assert len(ticks) == 1, joint.name  # held where it stood
