"""Emulated servo chains for the tests, reached through the real SDK's port and packet handler."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from motionkit.emulator import Emulator


@contextmanager
def sdk_chain(robot: Path, protocol: int = 2, **emulator: Any) -> Iterator[tuple[Any, Any, Emulator]]:
    """The chain of ``robot`` emulated (``emulator``: the Emulator's trace and extra options),
    with the SDK's ``PortHandler`` open on it at 1 Mbps and a ``PacketHandler`` of ``protocol``."""
    from dynamixel_sdk import PacketHandler, PortHandler

    with Emulator(robot, **emulator) as emu:
        port = PortHandler(emu.port)
        assert port.openPort() and port.setBaudRate(1_000_000)
        try:
            yield port, PacketHandler(float(protocol)), emu
        finally:
            port.closePort()
