"""What :class:`~motionkit.bus.dynamixel.DynamixelBus` needs of a port and a packet handler, as
typed Protocols, and the default port: the dynamixel-sdk's ``PortHandler`` on a serial line.

A bus is given a port factory (a callable from the port's name to a :class:`Port`), so another
port, such as the benchmark's in-memory one, plugs in without the bus knowing.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import select
from collections.abc import Callable, Iterator, Sequence
from functools import cache
from typing import Any, Protocol

from motionkit.errors import BusError, PortError


class Port(Protocol):
    """The SDK's ``PortHandler`` surface that the SDK's packet handler and our bus use, and
    three things of the line beneath it: how many bytes are in, waiting for bytes without
    spinning, and throwing away what came."""

    is_open: bool
    is_using: bool
    packet_timeout: float  # ms, set by setPacketTimeout
    tx_time_per_byte: float  # ms
    latency_timer_ms: float  # the adapter's: an answer is awaited 2 x this + 2 ms past its wire time

    def openPort(self) -> bool:
        """Open the device; whether it opened."""

    def closePort(self) -> None:
        """Close the device."""

    def setBaudRate(self, baudrate: int) -> bool:
        """Set the line's rate, bits per second; whether it could be set."""

    def clearPort(self) -> None:
        """What the SDK calls before each instruction it sends."""

    def writePort(self, packet: Sequence[int]) -> int:
        """Send ``packet``; the bytes written."""

    def readPort(self, length: int) -> Sequence[int]:
        """Up to ``length`` bytes received, without waiting."""

    def setPacketTimeout(self, packet_length: int) -> None:
        """Start the wait for an answer of ``packet_length`` bytes."""

    def setPacketTimeoutMillis(self, msec: float) -> None:
        """Start a wait of ``msec`` milliseconds."""

    def isPacketTimeout(self) -> bool:
        """Whether the wait is up."""

    def getTimeSinceStart(self) -> float:
        """Milliseconds since the wait began."""

    def bytes_waiting(self) -> int:
        """Bytes received and not yet read."""

    def wait_for_bytes(self, timeout_s: float) -> bool:
        """Sleep until bytes are in or ``timeout_s`` is up; whether any are in."""

    def discard_input(self) -> None:
        """Throw away what was received and not yet read."""


class PacketHandler(Protocol):
    """The SDK packet handler's calls that the bus makes (Protocol 1.0 and 2.0 alike)."""

    def getTxRxResult(self, result: int) -> str:
        """A result code in words."""

    def getRxPacketError(self, error: int) -> str:
        """A status packet's error in words."""

    def ping(self, port: Any, dxl_id: int) -> tuple[int, int, int]:
        """Ping ``dxl_id``: (model number, result, error)."""

    def read1ByteTxRx(self, port: Any, dxl_id: int, address: int) -> tuple[int, int, int]:
        """Read 1 byte at ``address``: (value, result, error)."""

    def read2ByteTxRx(self, port: Any, dxl_id: int, address: int) -> tuple[int, int, int]:
        """Read 2 bytes at ``address``: (value, result, error)."""

    def read4ByteTxRx(self, port: Any, dxl_id: int, address: int) -> tuple[int, int, int]:
        """Read 4 bytes at ``address``: (value, result, error)."""

    def readTxRx(self, port: Any, dxl_id: int, address: int, length: int) -> tuple[list[int], int, int]:
        """Read ``length`` bytes at ``address``: (bytes, result, error)."""

    def readRx(self, port: Any, dxl_id: int, length: int) -> tuple[list[int], int, int]:
        """Receive the answer to a read sent before: (bytes, result, error)."""

    def write1ByteTxRx(self, port: Any, dxl_id: int, address: int, data: int) -> tuple[int, int]:
        """Write 1 byte at ``address``: (result, error)."""

    def write2ByteTxRx(self, port: Any, dxl_id: int, address: int, data: int) -> tuple[int, int]:
        """Write 2 bytes at ``address``: (result, error)."""

    def write4ByteTxRx(self, port: Any, dxl_id: int, address: int, data: int) -> tuple[int, int]:
        """Write 4 bytes at ``address``: (result, error)."""

    def syncWriteTxOnly(self, port: Any, address: int, length: int, param: list[int], param_length: int) -> int:
        """Send a Sync Write (no answer comes): the result."""

    def syncReadTx(
        self, port: Any, address: int, length: int, param: list[int], param_length: int, fast_option: bool
    ) -> int:
        """Send a Sync Read (Fast Sync Read with ``fast_option``): the result."""

    def fastSyncReadRx(self, port: Any, dxl_id: int, length: int) -> tuple[list[int], int, int]:
        """Receive a Fast Sync Read's one status packet: (its bytes, result, error)."""


PortFactory = Callable[[str], Port]

SDK_MAJOR = 4  # the dynamixel-sdk motionkit is written against (3.x crashes or hangs in sync reads)


def require_sdk(installed: str | None = None) -> None:
    """Refuse a dynamixel-sdk other than 4.x, in words (BusError): with 3.7 a Protocol 2.0 play
    crashes in ``syncReadTx`` and a Protocol 1.0 play hangs. ``installed``: the version to judge
    (default: the one installed)."""
    from importlib import metadata

    try:
        version = installed or metadata.version("dynamixel-sdk")
    except metadata.PackageNotFoundError:
        raise BusError("the dynamixel-sdk is not installed: pip install 'dynamixel-sdk>=4,<5'") from None
    major = version.split(".")[0]
    if not major.isdigit() or int(major) != SDK_MAJOR:
        raise BusError(
            f"motionkit needs dynamixel-sdk {SDK_MAJOR}.x, and {version} is installed: "
            "pip install 'dynamixel-sdk>=4,<5'"
        )


@contextlib.contextmanager
def exclusive(device: str) -> Iterator[None]:
    """The serial device ``device`` taken for this process before anything touches the line:
    an advisory lock on the device itself (``flock``, as pyserial's own ``exclusive`` takes),
    got through a descriptor that sets nothing on the line, so a second program that asks for a
    port in use is refused before it could flush the first's answers or change its baud rate.
    PortError ("port busy") if another process holds it; a device that cannot be opened is left
    for the port's own open to refuse in its words."""
    try:
        fd = os.open(device, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError:
        yield
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise PortError(f"port busy: another program (another motionkit?) has {device} open") from None
        yield
    finally:
        os.close(fd)


LATENCY_VARIABLE = "MOTIONKIT_LATENCY_TIMER_MS"


def configured_latency_ms() -> float:
    """The USB adapter's latency timer the SDK is to wait for, ms: ``MOTIONKIT_LATENCY_TIMER_MS``
    where the environment gives it (an adapter set otherwise than FTDI's 16 ms, or an emulated
    chain on a loaded machine: the test suite gives 100), else the SDK's own default. Read here,
    never set in the SDK: its module global would change every other port in the process."""
    from dynamixel_sdk import port_handler

    given = os.environ.get(LATENCY_VARIABLE)
    if given is None:
        return float(port_handler.LATENCY_TIMER)
    if not given.isdigit() or int(given) < 1:
        raise BusError(f"{LATENCY_VARIABLE} must be a whole number of milliseconds, got {given!r}")
    return float(given)


_READ_NAP_S = 0.0005  # the longest a read of the SDK's sleeps on a quiet line before it looks again


@cache
def _sdk_port_class() -> type:
    from dynamixel_sdk import PortHandler

    class SdkPort(PortHandler):  # type: ignore[misc]  # the SDK is untyped
        """The SDK's port on a serial line (pyserial), with the line's own calls, waiting for an
        answer by its own latency timer (the SDK's waits by a module global)."""

        def __init__(self, name: str) -> None:
            super().__init__(name)
            self.latency_timer_ms = configured_latency_ms()

        def setPacketTimeout(self, packet_length: int) -> None:
            # the SDK's formula, with this port's latency timer
            self.packet_timeout = self.tx_time_per_byte * packet_length + 2.0 * self.latency_timer_ms + 2.0
            self.packet_start_time = self.getCurrentTime()

        def readPort(self, length: int) -> Any:
            # the SDK reads in a loop without a pause until its answer is in: with none waiting,
            # sleep on the line until bytes land (or _READ_NAP_S), so the wait takes no core. A
            # loop under real-time scheduling that spins keeps the kernel's own workers, which
            # move the bytes it waits for, off its core (Poppy's two Protocol 1.0 buses read
            # servo by servo at 50 Hz beside two CPU burners: 27-67 missed deadlines in 3 s and a
            # bus that once failed to open, before; none missed in 4 runs, after).
            if not self.ser.in_waiting:
                select.select([self.ser.fileno()], [], [], _READ_NAP_S)
            return super().readPort(length)

        def bytes_waiting(self) -> int:
            return int(self.ser.in_waiting)

        def wait_for_bytes(self, timeout_s: float) -> bool:
            return bool(select.select([self.ser.fileno()], [], [], max(0.0, timeout_s))[0])

        def discard_input(self) -> None:
            self.ser.reset_input_buffer()

    return SdkPort


def sdk_port(name: str) -> Port:
    """The default port factory: the dynamixel-sdk's ``PortHandler`` for the device ``name``."""
    port: Port = _sdk_port_class()(name)
    return port


def sdk_packet_handler(protocol: int) -> PacketHandler:
    """The dynamixel-sdk's packet handler for Protocol ``protocol`` (1 or 2)."""
    from dynamixel_sdk import PacketHandler as SdkPacketHandler

    handler: PacketHandler = SdkPacketHandler(float(protocol))
    return handler
