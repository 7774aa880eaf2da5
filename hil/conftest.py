"""Hardware in the loop: a real robot when --port names its adapter, the emulated chain otherwise."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

import motionkit as mk
from motionkit.bus.dynamixel import DynamixelBus
from motionkit.emulator import Emulator
from motionkit.profiles import Robot

ROOT = Path(__file__).resolve().parent.parent


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("motionkit hardware in the loop")
    group.addoption("--port", default=None, help="serial port of a real robot (default: the emulated chain)")
    group.addoption("--robot", default=str(ROOT / "profiles" / "hexapod" / "robot.toml"), help="its robot.toml")


@pytest.fixture(scope="session")
def robot(request: pytest.FixtureRequest) -> Robot:
    return mk.load_robot(request.config.getoption("--robot"))


@pytest.fixture(scope="session")
def bus(request: pytest.FixtureRequest, robot: Robot) -> Iterator[DynamixelBus]:
    port = request.config.getoption("--port")
    if port is None:
        with Emulator(robot.path) as emu, DynamixelBus(robot, emu.port) as bus:
            yield bus
            bus.torque(False)
    else:
        with DynamixelBus(robot, port) as bus:
            yield bus
            bus.torque(False)  # safety first: limp at the end
