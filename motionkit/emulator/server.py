"""The emulator process: a chain of servos on a pseudo-terminal, in real time.

It prints the device path on its first line of output, then serves until SIGINT or SIGTERM.
Lines on its ``commands`` input (standard input for ``motionkit emulate``) pose limp servos by
hand: ``hand ID DEG`` puts the joint of servo ``ID`` at ``DEG`` degrees, as a person would; each
is answered on the output, ``moved ID`` or ``refused: why`` (a servo with torque on resists).
``faults`` makes the timed faults begin now, answered ``faults from SECONDS``.
Packets take their wire time (10 bits a byte at the robot's baud rate) in both directions, and
each servo waits its Return Delay Time before answering, so timing measured against the
emulator means what it would mean on a real bus. Keep it in its own process: in a thread of the
client, the SDK's busy polling and the interpreter's switching would distort that timing.
"""

from __future__ import annotations

import heapq
import json
import math
import os
import pty
import select
import signal
import time
import tty
from pathlib import Path
from typing import IO

from motionkit.bus import wire
from motionkit.emulator.chain import Faults, ServoChain, decode, wire_time_s
from motionkit.profiles.robot import Robot

_SPIN_S = 0.002  # the last stretch before a reply is due is spun, not slept
_SYNC_S = 0.005  # the longest the loop sleeps
# After an answer the line is polled this long, not slept on: a host in a tight loop sends its
# next packet within a fraction of a millisecond, and waking up to it would be charged as wire time.
_LINGER_S = 0.0005
_LAG_S = 0.001  # physics is let lag the clock by this much before it catches up
# The line is read no further ahead than this: a host that writes faster than the line carries
# its bytes fills the pty's buffer and is held up, as a real adapter's buffer would hold it.
_READ_AHEAD_S = 0.001
_CHUNK = 256
_PARENT_CHECK_S = 0.5


class _Stop(Exception):
    pass


def _command(chain: ServoChain, line: str, answer: IO[str] | None, now: float) -> None:
    """One line of input, answered by one line: ``hand ID DEG`` by ``moved ID`` or ``refused: why``;
    ``faults`` (the timed faults begin now) by ``faults from SECONDS``."""
    words = line.split()
    if not words:
        return
    if words == ["faults"]:
        chain.arm_faults(now)
        reply = f"faults from {now:.3f} s"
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
        return f"refused: cannot read {line.strip()!r}; expected 'hand ID DEG' or 'faults'"
    refused = chain.move_by_hand(servo_id, math.radians(degrees))
    return f"refused: {refused}" if refused else f"moved {servo_id}"


def serve(
    robot: Robot,
    faults: Faults | None = None,
    trace: Path | None = None,
    wire_time: bool = True,
    start_rad: list[float] | None = None,
    announce: IO[str] | None = None,
    firmware: int = 52,
    commands: int | None = None,
) -> None:
    """Open a pty, announce its device path, and answer on it until stopped; read ``hand``
    lines from the file descriptor ``commands`` (see the module docstring)."""
    master, slave = pty.openpty()
    tty.setraw(slave)  # no echo, no line editing: bytes pass as they are
    path = os.ttyname(slave)
    chain = ServoChain(robot, start_rad, faults, firmware)
    parser = wire.Parser2() if robot.protocol == 2 else wire.Parser1()
    baud = robot.baud if wire_time else 0
    log = trace.open("w", encoding="utf-8", buffering=1) if trace else None

    def stop(*_: object) -> None:
        raise _Stop

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    if announce is not None:
        announce.write(f"{path}\n")
        announce.flush()
    parent = os.getppid()  # an emulator outlives no one: when its parent dies, it ends too
    epoch = time.monotonic()
    checked = epoch
    line_free = 0.0
    due: list[tuple[float, int, bytes]] = []
    order = 0
    typed = b""
    linger_until = 0.0
    try:
        while True:
            now = time.monotonic() - epoch
            wait = _SYNC_S if not due else max(0.0, min(_SYNC_S, due[0][0] - now - _SPIN_S))
            if now < linger_until:
                wait = 0.0  # just answered: the host's next packet comes soon, catch it as it lands
            listen = line_free <= now + _READ_AHEAD_S
            if not listen:
                wait = max(0.0, min(wait, line_free - now - _READ_AHEAD_S))
            inputs = ([master] if listen else []) + ([commands] if commands is not None else [])
            ready, _, _ = select.select(inputs, [], [], wait)
            now = time.monotonic() - epoch
            if commands is not None and commands in ready:
                ready.remove(commands)
                chunk = os.read(commands, 4096)
                if not chunk:
                    commands = None  # the input closed: no more hands
                typed += chunk
                *lines, typed = typed.split(b"\n")
                for line in lines:
                    _command(chain, line.decode("utf-8", "replace"), announce, now)
            if ready:
                data = os.read(master, _CHUNK)
                for packet in parser.feed(data):
                    arrived = max(now, line_free) + wire_time_s(len(packet.raw), baud)
                    line_free = arrived
                    replies = chain.handle(packet, arrived)
                    for reply in replies:
                        at = arrived + reply.delay_s + wire_time_s(len(reply.data), baud)
                        line_free = max(line_free, at)
                        order += 1
                        heapq.heappush(due, (at, order, reply.data))
                    if log is not None:
                        record = {"t_s": round(now, 6), "protocol": robot.protocol, **decode(packet, robot.protocol)}
                        # when each answer starts after the instruction ends (its return delay)
                        record["replies"] = [{"id": r.servo_id, "after_us": round(r.delay_s * 1e6, 1)} for r in replies]
                        log.write(json.dumps(record) + "\n")
            elif listen:
                for packet in parser.idle():  # a quiet line ends any partial packet
                    for reply in chain.handle(packet, now):
                        order += 1
                        heapq.heappush(
                            due, (now + reply.delay_s + wire_time_s(len(reply.data), baud), order, reply.data)
                        )
            while due and due[0][0] - (time.monotonic() - epoch) <= _SPIN_S:
                at, _, data = heapq.heappop(due)
                while time.monotonic() - epoch < at:
                    pass
                os.write(master, data)
                linger_until = time.monotonic() - epoch + _LINGER_S
            now = time.monotonic() - epoch
            if now - (checked - epoch) > _PARENT_CHECK_S:
                checked = time.monotonic()
                if os.getppid() != parent:
                    raise _Stop
            # physics catches up off the reply path: when it lags, no reply is due soon, and the
            # host's next packet is not expected now (reading it late would charge it wire time)
            if now >= linger_until and now - chain.physics.t_s > _LAG_S and (not due or due[0][0] - now > _LAG_S):
                chain.sync(now)
    except _Stop:
        pass
    finally:
        if log is not None:
            log.close()
        os.close(master)
        os.close(slave)
