"""Lines in the host's process for the benchmarks: a loopback port that answers at once, and
the wire model, whose answers become readable byte by byte as they would cross the wire.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Sequence
from typing import TYPE_CHECKING

from motionkit.profiles.robot import Robot

if TYPE_CHECKING:
    pass


class LoopbackPort:
    """An in-memory port that answers every instruction at once with a status recorded from the
    emulator's chain: what is left of a cycle's time is the host's own work (SDK and motionkit)."""

    def __init__(self, robot_path: str) -> None:
        from motionkit.bus.dynamixel import wire
        from motionkit.emulator.chain import ServoChain
        from motionkit.profiles import load_robot

        self.chain = ServoChain(load_robot(robot_path))
        self.parser: wire.Parser2 | wire.Parser1 = wire.Parser2()
        self.replies: dict[bytes, bytes] = {}  # instruction -> recorded answer
        self.queue = bytearray()
        self.is_using = False
        self.is_open = False
        self.packet_timeout = 0.0
        self.tx_time_per_byte = 0.0  # ms: no line, so no wire time
        self.latency_timer_ms = 16.0  # an FTDI adapter's default (no adapter here: it waits on nothing)

    def openPort(self) -> bool:
        """Open: always."""
        self.is_open = True
        return True

    def setBaudRate(self, baudrate: int) -> bool:
        """Any rate: there is no line."""
        return True

    def lock(self) -> None:
        """Nothing to lock: the port is this process's own."""
        pass

    def clearPort(self) -> None:
        """Drop the answers not yet read."""
        self.queue.clear()

    def bytes_waiting(self) -> int:
        """Bytes of answer not yet read."""
        return len(self.queue)

    def wait_for_bytes(self, timeout_s: float) -> bool:
        """Whether an answer is in (it is at once, or never): no waiting."""
        return bool(self.queue)  # an answer is in at once, or never

    def discard_input(self) -> None:
        """Drop the answers not yet read."""
        self.queue.clear()

    def getTimeSinceStart(self) -> float:
        """No time passes on this port, ms."""
        return 0.0

    def writePort(self, packet: Sequence[int]) -> int:
        """Take an instruction; queue the chain's answer to it (recorded the first time)."""
        raw = bytes(packet)
        if raw not in self.replies:
            answers = [r.data for p in self.parser.feed(raw) for r in self.chain.handle(p, 0.0)]
            self.replies[raw] = b"".join(answers)
        self.queue += self.replies[raw]
        return len(raw)

    def readPort(self, length: int) -> bytes:
        """Up to ``length`` bytes of the queued answers."""
        chunk = bytes(self.queue[:length])
        del self.queue[:length]
        return chunk

    def setPacketTimeout(self, packet_length: int) -> None:
        """No timeout: answers are in at once."""
        pass

    def setPacketTimeoutMillis(self, msec: float) -> None:
        """No timeout: answers are in at once."""
        pass

    def isPacketTimeout(self) -> bool:
        """Timed out exactly when nothing more will come (the queue is empty)."""
        return not self.queue

    def closePort(self) -> None:
        """Close."""
        self.is_open = False


class WirePort(LoopbackPort):
    """A :class:`LoopbackPort` on a modelled line: half duplex at ``baud`` (10 bits a byte), each
    answer readable byte by byte as it would cross the wire after the instruction has, with no
    return delay; the servos' answers are recorded from the emulator's chain. Several of them
    are several lines side by side, in this process: what they measure is the host's work and
    the wires' time together, without the emulator processes (which on a small machine take the
    cores the host needs)."""

    def __init__(self, robot: Robot, baud: int) -> None:
        from motionkit.bus.dynamixel import wire
        from motionkit.emulator.chain import ServoChain

        self.chain = ServoChain(robot)
        self.parser = wire.Parser2() if robot.protocol == 2 else wire.Parser1()
        self.replies = {}
        self.queue = bytearray()
        self.is_using = False
        self.is_open = False
        self.packet_timeout = 0.0
        self.latency_timer_ms = 16.0  # an FTDI adapter's default, as the SDK assumes
        self.byte_s = 10.0 / baud
        self.tx_time_per_byte = self.byte_s * 1e3
        # the answers owed, in order: (when the first byte is in, monotonic s; bytes), one byte
        # crossing every byte_s after that
        self.owed: deque[tuple[float, int]] = deque()
        self.line_free = 0.0
        self.started = 0.0

    def writePort(self, packet: Sequence[int]) -> int:
        """The instruction crosses the line, then the answer does, byte by byte: the answer the
        chain gave it the first time (so the servos' side costs this process nothing, and they
        stand where they started)."""
        raw = bytes(packet)
        if raw not in self.replies:
            self.replies[raw] = b"".join(r.data for p in self.parser.feed(raw) for r in self.chain.handle(p, 0.0))
        answer = self.replies[raw]
        at = max(time.monotonic(), self.line_free) + len(raw) * self.byte_s
        self.queue += answer
        if answer:
            self.owed.append((at + self.byte_s, len(answer)))
        self.line_free = at + len(answer) * self.byte_s
        return len(raw)

    def _arrived(self) -> int:
        now = time.monotonic()
        count = 0
        for first, size in self.owed:
            if first > now:
                break
            crossed = min(size, 1 + int((now - first) / self.byte_s))
            count += crossed
            if crossed < size:
                break
        return count

    def bytes_waiting(self) -> int:
        """Bytes that have crossed the line and are not yet read."""
        return self._arrived()

    def wait_for_bytes(self, timeout_s: float) -> bool:
        """Asleep until the next byte is in, or ``timeout_s``."""
        if self._arrived():
            return True
        if not self.owed:
            time.sleep(max(0.0, timeout_s))
            return False
        due = self.owed[0][0] - time.monotonic()
        time.sleep(max(0.0, min(due, timeout_s)))
        return bool(self._arrived())

    def readPort(self, length: int) -> bytes:
        """Up to ``length`` bytes of what has crossed."""
        count = min(length, self._arrived())
        chunk = bytes(self.queue[:count])
        del self.queue[:count]
        left = count
        while left:
            first, size = self.owed.popleft()
            if size > left:  # part of this answer is read: the rest is still owed, a byte each byte_s
                self.owed.appendleft((first + left * self.byte_s, size - left))
                break
            left -= size
        return chunk

    def clearPort(self) -> None:
        """Drop what is owed."""
        self.queue.clear()
        self.owed.clear()

    def discard_input(self) -> None:
        """Drop what is owed."""
        self.clearPort()

    def setPacketTimeout(self, packet_length: int) -> None:
        """The SDK's timeout: the packet's wire time and 2 ms."""
        self.started = time.monotonic()
        self.packet_timeout = self.tx_time_per_byte * packet_length + 2.0

    def setPacketTimeoutMillis(self, msec: float) -> None:
        """A timeout of ``msec`` from now."""
        self.started = time.monotonic()
        self.packet_timeout = msec

    def getTimeSinceStart(self) -> float:
        """Ms since the timeout was set."""
        return (time.monotonic() - self.started) * 1e3

    def isPacketTimeout(self) -> bool:
        """Whether the timeout is up."""
        return self.getTimeSinceStart() > self.packet_timeout
