"""The emulator process: a chain of servos on a pseudo-terminal, in real time.

It prints the device path on its first line of output, then serves until SIGINT or SIGTERM.
Lines on its ``commands`` input (standard input for ``motionkit emulate``) pose limp servos by
hand: ``hand ID DEG`` puts the joint of servo ``ID`` at ``DEG`` degrees, as a person would; each
is answered on the output, ``moved ID`` or ``refused: why`` (a servo with torque on resists).
``faults`` makes the timed faults begin now, answered ``faults from SECONDS``; ``stats`` is
answered with how late the replies went out and whether the host flushes its output
(``replies N late p50 P p99 Q max R us flushes yes``).

Time is kept as a servo keeps it, whatever the host does on the line:
- the servos' controllers run every 1 ms period: the model is brought up to each instruction's
  arrival (a few periods since the last, as the loop never sleeps past 5 ms), and a chain that
  has settled stays as it is without stepping, so a host that comes back after seconds of quiet
  is answered as promptly as one that polls back to back;
- everything the host writes is taken off the pseudo-terminal as soon as it lands, and each
  instruction is carried out when its last byte would have crossed the wire at the host's baud
  rate (10 bits a byte); a client that flushes its output loses nothing already written. Only
  while more than an adapter's buffer (``ADAPTER_BUFFER``) is still to cross is the line left
  unread, so a host that writes faster than the wire carries is held up, as by a real adapter;
- the host's baud rate is read from the pseudo-terminal's own settings: servos at another rate
  hear noise and do not answer, as on a real bus;
- each servo answers after its Return Delay Time, and an answer goes out when its last byte
  would have crossed the wire. The loop sleeps until the next thing is due (no spinning: a
  spinning emulator would take the core that the kernel needs to move the host's bytes).
Keep it in its own process: in a thread of the client, the SDK's busy polling and the
interpreter's switching would distort that timing.
"""

from __future__ import annotations

import ctypes
import fcntl
import heapq
import json
import math
import os
import pty
import select
import signal
import struct
import termios
import time
import tty
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import IO

from motionkit.bus.dynamixel import wire
from motionkit.bus.dynamixel.protocol import heard, wire_time_s
from motionkit.emulator.chain import Faults, ServoChain, decode
from motionkit.profiles.robot import Robot
from motionkit.scheduler import ask_realtime, leave_realtime

_WAKE_EARLY_S = 150e-6  # a sleep for a reply ends this early; the rest is spun
# For this long after bytes cross either way, the line is polled rather than slept on: a host in
# a tight loop sends its next packet within a fraction of a millisecond, and catching it as it
# lands keeps the wire time charged to it true.
_LINGER_S = 0.0005
# The kernel moves what the host writes into the pseudo-terminal a little later, on a worker
# thread, and a host that flushes its output before each instruction (pyserial's
# reset_output_buffer, as pypot does) discards what was not yet moved. That worker starts far
# sooner while the CPUs are busy (measured on Linux 6 in a VM: of writes flushed 100 us later,
# 12 % lost beside a reader asleep, 1 % beside one polling; sleeping even 50 us between polls
# loses a third). The pseudo-terminal reports such flushes (packet mode), so for a host seen to
# flush, the line is polled this long after traffic, to cover the host's time between a reply
# and its next instructions; other hosts cost no CPU for it.
_FLUSHER_LINGER_S = 0.005
_SYNC_S = 0.005  # the longest the loop sleeps: the servos' physics never lags further behind
_QUIET_S = 0.002  # a line quiet this long after a partial packet will not complete it
# Bytes written but not yet across the wire that the emulator takes in before it leaves the line
# unread (the host then waits, as for a USB adapter's buffer): the 4 KB write buffer of Linux's
# usb-serial drivers. The pseudo-terminal buffers more in front of it (about 17 KB on Linux 6).
ADAPTER_BUFFER = 4096
_PARENT_CHECK_S = 0.5
_PR_SET_TIMERSLACK = 29


class _Stop(Exception):
    pass


def _command(chain: ServoChain, replies: _Replies, line: str, answer: IO[str] | None, now: float) -> None:
    """One line of input, answered by one line: ``hand ID DEG`` by ``moved ID`` or ``refused: why``;
    ``faults`` (the timed faults begin now) by ``faults from SECONDS``; ``stats`` by the replies'
    lateness."""
    words = line.split()
    if not words:
        return
    if words == ["faults"]:
        chain.arm_faults(now)
        reply = f"faults from {now:.3f} s"
    elif words == ["stats"]:
        reply = replies.stats()
    else:
        reply = _hand(chain, line, words)
    if answer is not None:
        answer.write(reply + "\n")
        answer.flush()


def _hand(chain: ServoChain, line: str, words: list[str]) -> str:
    """A ``hand ID DEG`` line: what to answer."""
    try:
        if words[0] != "hand" or len(words) != 3:
            raise ValueError
        servo_id, degrees = int(words[1]), float(words[2])
    except ValueError:
        return f"refused: cannot read {line.strip()!r}; expected 'hand ID DEG', 'faults' or 'stats'"
    refused = chain.move_by_hand(servo_id, math.radians(degrees))
    return f"refused: {refused}" if refused else f"moved {servo_id}"


class _Replies:
    """Status packets waiting for their time, and how late each went out."""

    def __init__(self) -> None:
        self.due: list[tuple[float, int, bytes]] = []
        self.order = 0
        self.late_s: deque[float] = deque(maxlen=100_000)
        self.host_flushes = False  # whether the host has flushed its output (see _FLUSHER_LINGER_S)
        self.early_s = _WAKE_EARLY_S  # how early a sleep for a reply ends, the rest spun (0: none)

    def add(self, at: float, data: bytes) -> None:
        self.order += 1
        heapq.heappush(self.due, (at, self.order, data))

    def send_due(self, master: int, now: float, clock: Callable[[], float]) -> int:
        """Write the replies due by ``now`` plus the wake-up margin, each at its time: the last
        stretch is spun, since a sleeping process wakes tens of microseconds late."""
        sent = 0
        while self.due and self.due[0][0] <= now + self.early_s:
            at, _, data = heapq.heappop(self.due)
            while clock() < at:
                pass
            os.write(master, data)
            self.late_s.append(max(0.0, clock() - at))
            sent += 1
        return sent

    def stats(self) -> str:
        flushes = f"flushes {'yes' if self.host_flushes else 'no'}"
        if not self.late_s:
            return f"replies 0 {flushes}"
        late = sorted(self.late_s)
        p50, p99 = late[len(late) // 2], late[min(len(late) - 1, int(0.99 * len(late)))]
        return f"replies {len(late)} late p50 {p50 * 1e6:.0f} p99 {p99 * 1e6:.0f} max {late[-1] * 1e6:.0f} us {flushes}"


def serve(
    robot: Robot,
    faults: Faults | None = None,
    trace: Path | None = None,
    wire_time: bool = True,
    start_rad: list[float] | None = None,
    announce: IO[str] | None = None,
    firmware: int | None = None,
    commands: int | None = None,
    realtime: bool = True,
) -> None:
    """Open a pty, announce its device path, and answer on it until stopped; read command
    lines from the file descriptor ``commands`` (see the module docstring). ``realtime``: ask
    the OS for real-time scheduling where it permits it (the emulator stands in for servos,
    which a loaded host does not slow down)."""
    if realtime:
        realtime = ask_realtime().policy == "SCHED_FIFO"
    else:
        leave_realtime()  # a process started by a real-time one inherits its scheduling
    chain = ServoChain(robot, start_rad, faults, firmware)
    master, slave = pty.openpty()
    tty.setraw(slave)  # no echo, no line editing: bytes pass as they are
    os.set_blocking(master, False)
    fcntl.ioctl(master, termios.TIOCPKT, struct.pack("i", 1))  # told when the host flushes (see above)
    log = trace.open("w", encoding="utf-8", buffering=1) if trace else None
    _fine_timers()

    def stop(*_: object) -> None:
        raise _Stop

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    if announce is not None:
        announce.write(f"{os.ttyname(slave)}\n")
        announce.flush()
    try:
        _Server(chain, master, slave, log, wire_time, announce, commands, polls=not realtime).run()
    except _Stop:
        pass
    finally:
        if log is not None:
            log.close()
        os.close(master)
        os.close(slave)


class _Server:
    """The emulator's loop: replies out when due, instructions carried out when they have
    crossed the wire, the servos' physics kept running, and the line and the command input
    read as they come (see the module docstring)."""

    def __init__(
        self,
        chain: ServoChain,
        master: int,
        slave: int,
        log: IO[str] | None,
        wire_time: bool,
        announce: IO[str] | None,
        commands: int | None,
        polls: bool = True,
    ) -> None:
        self.chain, self.master, self.slave, self.log = chain, master, slave, log
        # while the host is busy on the line, poll it, and spin the last stretch before a reply
        # (the default); under real-time scheduling, sleep instead (it wakes on time): a real-time
        # process that spins keeps the kernel's own workers, which move the pseudo-terminal's
        # bytes, off its core (as the SDK's reads did: see motionkit.bus.dynamixel.port)
        self.polls = polls
        self.wire_time, self.announce, self.commands = wire_time, announce, commands
        self.protocol = chain.robot.protocol
        self.parser = wire.Parser2() if self.protocol == 2 else wire.Parser1()
        self.parent = os.getppid()  # an emulator outlives no one: when its parent dies, it ends too
        self.epoch = time.monotonic()
        self.checked = 0.0
        self.line_free = 0.0  # when everything the host has written so far has crossed the wire
        self.last_byte = 0.0  # when the host's last bytes were read
        self.last_traffic = 0.0  # when bytes last went either way
        self.arriving: deque[tuple[float, wire.Packet | wire.Corrupt, int]] = deque()  # (when across, packet, baud)
        self.replies = _Replies()
        if not polls:
            self.replies.early_s = 0.0
        self.typed = b""
        self.rate = host_baud(slave)  # the host's baud rate, as last read (at each read of its bytes)

    def clock(self) -> float:
        """Seconds since the emulator started."""
        return time.monotonic() - self.epoch

    def run(self) -> None:
        """Serve until stopped (SIGTERM, SIGINT, or the parent gone)."""
        while True:
            now = self.clock()
            self._deliver(now)
            self.chain.sync(now)  # the controllers run whatever the line does
            if now - self.checked > _PARENT_CHECK_S:
                self.checked = now
                if os.getppid() != self.parent:
                    raise _Stop
            ready = self._wait(now)
            now = self.clock()
            if self.commands is not None and self.commands in ready:
                self._read_commands(now)
            if self.master in ready:
                self._read_line(now)

    def _wire_s(self, size: int, baud: int) -> float:
        return wire_time_s(size, baud if self.wire_time else 0)

    def _deliver(self, now: float) -> None:
        """Replies due out; instructions that have crossed the wire carried out; a partial packet
        that a quiet line will not complete, ended."""
        if self.replies.send_due(self.master, now, self.clock):
            self.last_traffic = self.clock()
        while self.arriving and self.arriving[0][0] <= now:
            self._carry_out(*self.arriving.popleft())
            self.replies.send_due(self.master, self.clock(), self.clock)
        if len(self.parser.buffer) > 1 and now - self.last_byte > _QUIET_S:
            baud = host_baud(self.slave)
            for packet in self.parser.idle():
                self._carry_out(now, packet, baud)

    def _wait(self, now: float) -> list[int]:
        """Sleep until the next thing is due or input comes (poll while the host is busy)."""
        buffer_s = self._wire_s(ADAPTER_BUFFER, self.rate)
        listen = self.line_free - now < buffer_s or not self.wire_time
        wake = now + _SYNC_S
        if self.replies.due:
            wake = min(wake, self.replies.due[0][0] - self.replies.early_s)
        if self.arriving:
            wake = min(wake, self.arriving[0][0])
        if not listen:
            wake = min(wake, self.line_free - buffer_s)
        inputs = ([self.master] if listen else []) + ([self.commands] if self.commands is not None else [])
        timeout = max(0.0, wake - self.clock())
        linger = _FLUSHER_LINGER_S if self.replies.host_flushes else _LINGER_S
        lingering = linger - (self.clock() - self.last_traffic)
        if listen and lingering > 0:  # the host is busy on the line: poll it (see _LINGER_S), or wait on it
            timeout = 0.0 if self.polls else min(timeout, lingering)
        ready: list[int] = select.select(inputs, [], [], timeout)[0]
        return ready

    def _read_commands(self, now: float) -> None:
        assert self.commands is not None
        chunk = os.read(self.commands, 4096)
        if not chunk:
            self.commands = None  # the input closed: no more commands
        self.typed += chunk
        *lines, self.typed = self.typed.split(b"\n")
        for line in lines:
            _command(self.chain, self.replies, line.decode("utf-8", "replace"), self.announce, now)

    def _read_line(self, now: float) -> None:
        """What the host wrote, each packet due when it has crossed the wire at the host's rate;
        at a rate no servo runs at, noise that only takes its time on the wire."""
        self.rate = host_baud(self.slave)
        audible = any(heard(r.baud, self.rate) for r in self.chain.registers)
        chunk, flushed = _read_packet_mode(self.master)
        self.replies.host_flushes |= flushed
        if not chunk:
            return
        self.last_byte = self.last_traffic = now
        if not audible:
            self.line_free = max(now, self.line_free) + self._wire_s(len(chunk), self.rate)
            return
        for packet in self.parser.feed(chunk):
            self.line_free = max(now, self.line_free) + self._wire_s(len(packet.raw), self.rate)
            self.arriving.append((self.line_free, packet, self.rate))

    def _carry_out(self, at: float, packet: wire.Packet | wire.Corrupt, baud: int) -> None:
        answers = self.chain.handle(packet, at, baud)
        for reply in answers:
            done = at + reply.delay_s + self._wire_s(len(reply.data), baud)
            self.line_free = max(self.line_free, done)
            self.replies.add(done, reply.data)
        if self.log is not None:
            record = {"t_s": round(at, 6), "protocol": self.protocol, **decode(packet, self.protocol)}
            # when each answer starts after the instruction ends (its return delay)
            record["replies"] = [{"id": r.servo_id, "after_us": round(r.delay_s * 1e6, 1)} for r in answers]
            self.log.write(json.dumps(record) + "\n")


def _read_packet_mode(master: int) -> tuple[bytes, bool]:
    """What the host has written so far, and whether it flushed its output meanwhile: in packet
    mode each read of the master starts with a byte, 0 before data, else flags (TIOCPKT)."""
    try:
        chunk = os.read(master, 1 << 16)
    except OSError:  # nothing after all (or the host's side is closed for the moment)
        return b"", False
    if not chunk:
        return b"", False
    if chunk[0] == termios.TIOCPKT_DATA:
        return chunk[1:], False
    return b"", bool(chunk[0] & termios.TIOCPKT_FLUSHWRITE)


# TCGETS2 (asm-generic ioctls: x86, arm64, riscv): the termios2 the kernel keeps for a tty, with
# the rate as a number (c_ospeed), whichever way the host set it (a B constant or BOTHER)
_TCGETS2 = 0x802C542A
_TERMIOS2 = struct.Struct("4I B 19s 2I")
_B_RATES = {
    getattr(termios, f"B{r}"): r
    for r in (
        9600,
        19200,
        38400,
        57600,
        115200,
        230400,
        460800,
        500000,
        576000,
        921600,
        1000000,
        1152000,
        1500000,
        2000000,
        2500000,
        3000000,
        3500000,
        4000000,
    )
    if hasattr(termios, f"B{r}")
}


def host_baud(slave: int) -> int:
    """The baud rate the host has set on its side of the pseudo-terminal."""
    try:
        raw = fcntl.ioctl(slave, _TCGETS2, bytes(_TERMIOS2.size))
        return int(_TERMIOS2.unpack(raw)[-1])
    except OSError:
        return _B_RATES.get(termios.tcgetattr(slave)[5], 0)


def _fine_timers() -> None:
    """Ask Linux for 1 us timer slack (the default is 50 us), so that sleeping until a reply is
    due wakes within microseconds of it; elsewhere a no-op."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_TIMERSLACK, 1000, 0, 0, 0)
    except (OSError, AttributeError):
        pass
