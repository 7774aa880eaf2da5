"""DynamixelBus: real servos (or the emulator) through the official dynamixel-sdk.

Protocol 2.0 (X series) and 1.0 (AX series). Goals go out in one Sync Write (Bulk Write when
the models' goal fields differ); state comes back by Fast Sync Read, else Sync Read, else one
read per servo (the AX series has no sync read). SDK result codes become our exceptions in one
place, :meth:`DynamixelBus._check`, with the servo id, the instruction and the attempt count.
The state read also comes split in two (:class:`~motionkit.bus.base.PipelinedBus`), so a player
can send it and take its answer a cycle later.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import termios
import time
from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Concatenate, NamedTuple, ParamSpec, TypeVar

import numpy as np
from numpy.typing import NDArray

from motionkit.bus.base import BusState, ServoInfo, describe_hardware_error
from motionkit.bus.dynamixel.port import (
    PacketHandler,
    Port,
    PortFactory,
    exclusive,
    require_sdk,
    sdk_packet_handler,
    sdk_port,
)
from motionkit.bus.dynamixel.protocol import (
    BROADCAST_ID,
    COMM_RX_CORRUPT,
    COMM_RX_TIMEOUT,
    COMM_SUCCESS,
    COMM_TX_FAIL,
    FAST_READ_FIRMWARE,
    X_VELOCITY_UNIT_RAD_S,
)
from motionkit.curve import FloatArray
from motionkit.errors import BusError, CommError, PortError, ServoError
from motionkit.profiles.robot import Joint, Robot
from motionkit.servo_models import catalogue

require_sdk()  # a 3.x SDK would crash or hang mid-play: refused here, in words

RETRIES = 3
# The player's state read is tried again for this long before it is a CommError: the servos'
# bus watchdog (0.5 s) would have stopped them by then anyway, and a line or a host that stalls
# for less (a USB hub, a busy machine) answers in the end.
READ_PATIENCE_S = 0.5
# An answer owed is slept on until this long before its wire time says it is in, then polled for,
# up to this long after: waking a sleeping process when the bytes land costs a small machine a
# fifth of a millisecond, a fifteenth of a cycle at 300 Hz.
_POLL_S = 0.00025


def latency_timer_ms(port: str) -> int | None:
    """The USB serial adapter's latency timer, where Linux exposes it."""
    name = Path(os.path.realpath(port)).name
    node = Path("/sys/bus/usb-serial/devices") / name / "latency_timer"
    try:
        return int(node.read_text().strip())
    except (OSError, ValueError):
        return None


P = ParamSpec("P")
R = TypeVar("R")


def _port_errors(method: Callable[Concatenate[DynamixelBus, P], R]) -> Callable[Concatenate[DynamixelBus, P], R]:
    """The port itself failing (an adapter unplugged, the emulator gone: pyserial raises OSErrors,
    and termios errors from its flushes) becomes a CommError that says so, like every other bus
    failure."""

    def guarded(self: DynamixelBus, /, *args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return method(self, *args, **kwargs)
        except (OSError, termios.error) as err:
            raise CommError(
                f"{self.port_name}: the port failed ({err}); is the adapter still connected and powered?"
            ) from None

    guarded.__name__, guarded.__doc__ = method.__name__, method.__doc__
    return guarded


class _Answer(NamedTuple):
    """What a state read's answer gave: each servo's (ticks, velocity, alert) fields, or None and
    why (the SDK's result), with the ids missing from an answer that came short."""

    fields: list[tuple[int, float, bool]] | None
    result: int
    silent: tuple[int, ...] = ()


class _Received:
    """An answer already read off the line, as a port the SDK's parser can read it from."""

    def __init__(self, data: bytes) -> None:
        self.data = bytearray(data)
        self.is_using = True

    def readPort(self, length: int) -> bytes:  # the SDK port interface, by its names
        chunk = bytes(self.data[:length])
        del self.data[:length]
        return chunk

    def isPacketTimeout(self) -> bool:
        return True  # nothing more is coming: what is missing now is missing


class _Outgoing:
    """A port that keeps what the SDK writes to it: a packet built by the SDK before the line is
    free (while a state read's answer is still coming in), sent the moment it is."""

    def __init__(self) -> None:
        self.is_using = False
        self.packet = b""

    def clearPort(self) -> None:  # the SDK port interface, by its names
        pass

    def writePort(self, packet: list[int]) -> int:
        self.packet = bytes(packet)
        return len(self.packet)


class DynamixelBus:
    """Servos of ``robot`` on serial ``port``; see the module docstring.

    ``return_delay_us`` is written to every servo at open (0 by default: answer at once, the
    servo's own default is 500 us); ``None`` leaves it. ``notes`` says what open found and did.
    """

    def __init__(
        self,
        robot: Robot,
        port: str,
        baud: int | None = None,
        retries: int = RETRIES,
        return_delay_us: int | None = 0,
        port_factory: PortFactory = sdk_port,
    ) -> None:
        self.robot, self.port_name = robot, port
        self.baud = baud or robot.baud
        self.retries = retries
        self.return_delay_us = return_delay_us
        self.notes: list[str] = []
        self.port_factory = port_factory
        self._open_port: Port | None = None
        self._lock = contextlib.ExitStack()  # the port taken for this process (see port.exclusive)
        self._handler: PacketHandler | None = None
        self.protocol = robot.protocol
        self.fast_read = self.protocol == 2
        joints = robot.joints
        self._codec = robot.codec  # every joint's conversion at once: the cycle converts all together
        self._low = np.array([j.min_rad for j in joints]) - 1e-9
        self._high = np.array([j.max_rad for j in joints]) + 1e-9
        self._ids = [j.id for j in joints]
        # the state read: Present Velocity and Present Position, side by side in every X series
        # table (Protocol 1.0: Present Position and Present Speed, read servo by servo)
        table = joints[0].model.control_table
        self._position_address = table["Present Position"][0]
        if self.protocol == 2 and table["Present Velocity"][0] != self._position_address - 4:
            raise BusError(f"{joints[0].model.name}: Present Velocity is not just before Present Position")
        self._pending = 0  # a state read's answer is owed on the line: its bytes a servo (0: none)
        self._line_free = 0.0  # (monotonic s) when, by wire time, all sent and owed has crossed the line
        # answers taken off the line (None: the request was not sent), not yet collected, in the
        # order asked, each with its bytes a servo
        self._answers: deque[tuple[_Received | None, int]] = deque()
        # Protocol 1.0 reads servo by servo: a pipelined read (the player's) reads as many as fit
        # in this many seconds, round robin, the others keeping their last reading (None: all)
        self.read_budget_s: float | None = None
        self._share_next = 0
        self._share_last: list[tuple[int, float, bool]] | None = None

    # -------------------------------------------------------------------- open / close
    def __enter__(self) -> DynamixelBus:
        # (the port waits for answers by its adapter's latency timer: port.configured_latency_ms)
        self._lock.enter_context(exclusive(self.port_name))  # ours before the SDK touches the line
        try:
            self._open()
            self._handler = sdk_packet_handler(self.protocol)
            self._check_chain()
        except BaseException:
            self.close()
            raise
        return self

    def _open(self) -> None:
        self._open_port = self.port_factory(self.port_name)
        try:
            opened = self.port.openPort()
        except Exception as err:  # pyserial raises SerialException, OSError or ValueError
            raise PortError(f"cannot open {self.port_name}: {err}") from None
        if not opened:
            raise PortError(f"cannot open {self.port_name}")
        if not self.port.setBaudRate(self.baud):  # (the SDK reopens the port here)
            raise PortError(f"{self.baud} baud is not a rate the SDK can set")

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the port (the servos keep their last goals and torque), and let go of it."""
        if self._open_port is not None and self._open_port.is_open:
            self._open_port.closePort()
        self._lock.close()

    @property
    def port(self) -> Port:
        """The open port (BusError outside the ``with`` block)."""
        if self._open_port is None:
            raise BusError("the bus is not open: use it in a `with` block")
        return self._open_port

    @property
    def handler(self) -> PacketHandler:
        """The SDK's packet handler for the robot's protocol (BusError before the bus is open)."""
        if self._handler is None:
            raise BusError("the bus is not open: use it in a `with` block")
        return self._handler

    def _check_chain(self) -> None:
        latency = latency_timer_ms(self.port_name)
        if latency is not None and latency > 1:
            node = f"/sys/bus/usb-serial/devices/{Path(os.path.realpath(self.port_name)).name}/latency_timer"
            self.notes.append(
                f"warning: the USB adapter's latency timer is {latency} ms, which caps the loop rate; "
                f"fix: echo 1 | sudo tee {node}"
            )
        infos = self.ping()
        for info, joint in zip(infos, self.robot.joints, strict=True):
            if info.model != joint.model.name:
                raise BusError(
                    f"joint {joint.name}: id {joint.id} answered as {info.model}, robot.toml says {joint.model.name}"
                )
            self._check_position_limits(joint)
        old = [i for i in infos if i.firmware < FAST_READ_FIRMWARE]
        if self.protocol == 2 and old:
            self.fast_read = False
            self.notes.append(
                f"id {old[0].servo_id} has firmware v{old[0].firmware}, without Fast Sync Read "
                f"(v{FAST_READ_FIRMWARE}+): reading state by Sync Read"
            )
        if self.return_delay_us is not None:
            self._set_return_delay(self.return_delay_us)

    def _check_position_limits(self, joint: Joint) -> None:
        table = joint.model.control_table
        if "Max Position Limit" in table:
            high, low = self._read(joint, "Max Position Limit"), self._read(joint, "Min Position Limit")
        elif "CCW Angle Limit" in table:
            high, low = self._read(joint, "CCW Angle Limit"), self._read(joint, "CW Angle Limit")
        else:
            return
        for name, value in (("min_deg", joint.min_rad), ("max_deg", joint.max_rad)):
            tick = int(joint.to_ticks(value))
            if not low <= tick <= high:
                raise BusError(
                    f"joint {joint.name}: {name} {np.degrees(value):.1f} is tick {tick}, outside the servo's own "
                    f"position limits {low}..{high}; widen them on the servo or narrow robot.toml"
                )

    def _set_return_delay(self, micros: int) -> None:
        value = min(254, max(0, micros // 2))
        changed = []
        for joint in self.robot.joints:
            if self._read(joint, "Return Delay Time") == value:
                continue
            if self._read(joint, "Torque Enable"):
                self.notes.append(f"joint {joint.name}: torque is on, so its Return Delay Time was left as it is")
                continue
            self._write(joint, "Return Delay Time", value)
            changed.append(joint.name)
        if changed:
            self.notes.append(f"set Return Delay Time to {value * 2} us on {len(changed)} servo(s)")

    # ---------------------------------------------------------------- one place for errors
    def _check(
        self, result: int, error: int, servo_id: int | None, instruction: str, attempt: int, waited_s: float = 0.0
    ) -> None:
        if result != 0:
            where = f"id {servo_id}" if servo_id is not None else "the bus"
            over = f" over {waited_s:.2f} s" if waited_s else ""
            raise CommError(
                f"{where}: {instruction} failed after {attempt} attempt(s){over}: {self.handler.getTxRxResult(result)}"
                + (
                    f"; is {'id ' + str(servo_id) if servo_id is not None else 'the chain'} powered and at "
                    f"{self.baud} baud? try `motionkit scan`"
                    if result == COMM_RX_TIMEOUT
                    else ""
                ),
                servo_id,
                instruction,
                attempt,
            )
        if error & 0x7F:
            raise ServoError(
                f"id {servo_id}: {instruction} refused: {self.handler.getRxPacketError(error)}", servo_id or 0, error
            )

    def _retry(self, servo_id: int | None, instruction: str, call: Any) -> Any:
        self._take_answer()
        for attempt in range(1, self.retries + 1):
            value, result, error = call()
            if result == 0 or attempt == self.retries:
                if attempt > 1:
                    self._drain(1)  # an answer to an earlier attempt may still be on its way
                self._check(result, error, servo_id, instruction, attempt)
                return value, error
            self._drain(attempt)
        raise AssertionError("unreachable")

    def _drain(self, attempt: int) -> None:
        """After an attempt with no answer (or a garbled one): the answer may yet come, from a servo
        (or an emulator on a stalled machine) that answers late, and status packets carry no
        sequence number, so it would pass for the answer to the next instruction. Wait ``attempt``
        times the SDK's own wait for an answer, throwing away whatever arrives, then clear the line."""
        port = self.port
        end = time.monotonic() + attempt * (2 * port.latency_timer_ms + 2) / 1e3  # the SDK's timeout, less wire time
        while (left := end - time.monotonic()) > 0:
            if port.wait_for_bytes(left):
                port.discard_input()
                time.sleep(min(left, 0.001))  # let a burst land before the next look
        port.discard_input()

    def _read(self, joint: Joint, name: str) -> int:
        address, size = joint.model.control_table[name]
        reader = {1: self.handler.read1ByteTxRx, 2: self.handler.read2ByteTxRx, 4: self.handler.read4ByteTxRx}[size]
        value, _ = self._retry(joint.id, f"read {name}", lambda: reader(self.port, joint.id, address))
        return int(value)

    def _write(self, joint: Joint, name: str, value: int) -> None:
        address, size = joint.model.control_table[name]
        writer = {1: self.handler.write1ByteTxRx, 2: self.handler.write2ByteTxRx, 4: self.handler.write4ByteTxRx}[size]
        self._retry(joint.id, f"write {name}", lambda: (None, *writer(self.port, joint.id, address, value)))

    # ------------------------------------------------------------------ the ServoBus side
    @_port_errors
    def ping(self) -> tuple[ServoInfo, ...]:
        """What each joint's servo says of itself: id, model and firmware, in robot order."""
        names = {(m.protocol, m.model_number): m.name for m in catalogue().values()}
        found = []
        for joint in self.robot.joints:
            number, _ = self._retry(joint.id, "ping", lambda j=joint: self.handler.ping(self.port, j.id))
            firmware = self._read(joint, "Firmware Version")
            found.append(
                ServoInfo(joint.id, names.get((self.protocol, number), f"model {number}"), int(number), firmware)
            )
        return tuple(found)

    @_port_errors
    def read_register(self, joint: str, name: str) -> int:
        """One register of one joint's servo, by its control-table name (for checks and debugging)."""
        return self._read(self.robot.joint(joint), name)

    @_port_errors
    def arm_watchdog(self, seconds: float | None) -> None:
        """Arm the servos' Bus Watchdog (X series: 20 ms units, up to 2.54 s), or clear it with
        None: armed, a servo that hears nothing for that long stops by itself."""
        joints = [j for j in self.robot.joints if "Bus Watchdog" in j.model.control_table]
        if len(joints) != len(self.robot.joints):
            return  # the AX series has no watchdog
        value = 0 if seconds is None else max(1, min(127, round(seconds / 0.020)))
        self._sync_write("Bus Watchdog", [value] * len(joints))

    @_port_errors
    def tripped_watchdogs(self) -> tuple[int, ...]:
        """The joints (indices) whose servo's Bus Watchdog has tripped: it reads -1 once the
        servo heard nothing for its period, and from then on it stands still and refuses goals
        (answering reads all the same) until the watchdog is cleared."""
        joints = self.robot.joints
        tables = [j.model.control_table for j in joints]
        addresses = {t["Bus Watchdog"][0] for t in tables if "Bus Watchdog" in t}
        if self.protocol == 2 and len(addresses) == 1 and all("Bus Watchdog" in t for t in tables):
            # one (fast) sync read of the byte, about a millisecond: the player reads it back mid-play
            self._take_answer()
            sent = self.handler.syncReadTx(self.port, addresses.pop(), 1, self._ids, len(self._ids), self.fast_read)
            blocks = self._receive_blocks(1)[0] if sent == COMM_SUCCESS else None
            if blocks is not None:
                return tuple(k for k, (data, _) in enumerate(blocks) if data[0] >= 0x80)
            self._drain(1)  # then servo by servo, each with its retries
        tripped = []
        for index, joint in enumerate(joints):
            if "Bus Watchdog" in joint.model.control_table and self._read(joint, "Bus Watchdog") >= 0x80:
                tripped.append(index)
        return tuple(tripped)

    @_port_errors
    def torque(self, enabled: bool, joints: Sequence[int] | None = None) -> None:
        """Torque off, or on holding where each servo is: its Goal Position is set to its
        present position first, so a stale goal left in the servo cannot make it jump."""
        which = list(range(len(self.robot.joints)) if joints is None else joints)
        if enabled:
            present = self._ticks(self.read_state().positions_rad)
            self._sync_write("Goal Position", [int(present[i]) for i in which], which)
        self._sync_write("Torque Enable", [1 if enabled else 0] * len(which), which)

    @_port_errors
    def write_goals(self, positions_rad: FloatArray) -> None:
        """Goal positions of every joint, radians in robot order, in one Sync Write; BusError for a goal outside a
        joint's limits (nothing is sent)."""
        goals = np.asarray(positions_rad, dtype=np.float64)
        if goals.shape != (len(self.robot.joints),) or not np.all(np.isfinite(goals)):
            raise BusError(f"write_goals needs {len(self.robot.joints)} finite positions, got shape {goals.shape}")
        outside = np.flatnonzero((goals < self._low) | (goals > self._high))
        if outside.size:
            joint = self.robot.joints[int(outside[0])]
            goal = goals[outside[0]]
            raise BusError(f"joint {joint.name}: goal {np.degrees(goal):.2f} deg is outside its limits; not sent")
        self._sync_write("Goal Position", self._ticks(goals).tolist())

    def _ticks(self, positions_rad: FloatArray) -> NDArray[np.int64]:
        """Joint angles as each servo's position ticks."""
        return self._codec.ticks(positions_rad)

    def _sync_write(self, name: str, values: list[int], which: list[int] | None = None) -> None:
        """One value per joint (or per joint index in ``which``) to the register ``name``."""
        from dynamixel_sdk import GroupBulkWrite

        joints = self.robot.joints if which is None else [self.robot.joints[i] for i in which]
        fields = {j.model.control_table[name] for j in joints}
        out = _Outgoing()  # the SDK builds the packet now; it goes out once the line is free
        if len(fields) == 1:
            address, size = next(iter(fields))
            params: list[int] = []
            for servo_id, value in zip([j.id for j in joints], values, strict=True):
                params.append(servo_id)
                params += (value % (1 << (8 * size))).to_bytes(size, "little")
            result = self.handler.syncWriteTxOnly(out, address, size, params, len(params))
        else:
            group = GroupBulkWrite(out, self.handler)  # the models' fields differ
            for joint, value in zip(joints, values, strict=True):
                address, size = joint.model.control_table[name]
                group.addParam(joint.id, address, size, (value % (1 << (8 * size))).to_bytes(size, "little"))
            result = group.txPacket()
        self._check(result, 0, None, f"sync write {name}", 1)
        self._take_answer()
        self.port.clearPort()  # as the SDK's own send does
        written = self._send(out.packet)
        self._check(0 if written == len(out.packet) else COMM_TX_FAIL, 0, None, f"sync write {name}", 1)

    @_port_errors
    def read_state(self) -> BusState:
        """Where every joint is and how fast it moves, from one Fast Sync Read (or Sync Read, or reads one by one)."""
        self._take_answer()
        raw = self._read_x_state() if self.protocol == 2 else [self._read_p1_state(j) for j in self.robot.joints]
        return self._state(raw)

    # ------------------------------------------------------------ the PipelinedBus side
    @_port_errors
    def request_state(self, velocities: bool = True) -> None:
        """Send the state read (Protocol 2.0); :meth:`collect_state` takes the answer. Without
        ``velocities`` only Present Position is read (4 bytes a servo instead of 8: at 1 Mbps,
        0.7 ms less per read of 18 servos) and the state's velocities are NaN. Protocol 1.0 reads
        servo by servo, so there the whole read happens at the collect."""
        self._take_answer()
        length = 8 if velocities else 4
        if self.protocol == 2:
            address = self._position_address + 4 - length  # (Present Velocity and) Present Position
            ids, fast = self._ids, self.fast_read
            if self.handler.syncReadTx(self.port, address, length, ids, len(ids), fast) == 0:
                self._pending = length
                self._on_line(14 + len(ids) + self._answer_size(length))  # the instruction, then its answer
                return
        self._answers.append((None, length))  # not sent: the collect reads afresh

    @_port_errors
    def collect_state(self) -> BusState:
        """The answer to the earliest :meth:`request_state` not yet collected. Call it after the
        next ``write_goals`` (and the next request, even) to send those as early as the line
        allows: each takes the answer's bytes off the line first, and this parses them (with the
        SDK's own parser) afterwards."""
        if not self._answers:
            if not self._pending:
                raise BusError("collect_state without request_state")
            self._take_answer()
        received, length = self._answers.popleft()
        if received is not None:
            answer = self._x_receive(length, received)
            if answer.fields is not None:
                return self._state(answer.fields)
            # lost, late or garbled: let a late answer pass, then the ordinary read. A read asked
            # for since is given up too: its answer could not be told from the late one
            if self._pending:
                self._answers.append((None, self._pending))
                self._pending = 0
                self.port.is_using = False  # as the SDK's own receive would leave it
            self._drain(1)
        elif self.protocol == 1 and self.read_budget_s is not None:
            return self._read_share(self.read_budget_s)
        return self.read_state()

    def _read_share(self, budget_s: float) -> BusState:
        """Protocol 1.0: the servos read one by one, round robin from where the last share
        stopped, as many as fit in ``budget_s`` (one at least; all the first time); the others
        keep their last reading, and the state's ``fresh`` says which were read."""
        joints = self.robot.joints
        if self._share_last is None:
            self._share_last = [self._read_p1_state(j) for j in joints]
            return self._state(self._share_last)
        fresh = np.zeros(len(joints), dtype=bool)
        began = time.monotonic()
        while True:
            k = self._share_next
            self._share_last[k] = self._read_p1_state(joints[k])
            fresh[k] = True
            self._share_next = (k + 1) % len(joints)
            done = int(fresh.sum())
            spent = time.monotonic() - began
            if done == len(joints) or spent + spent / done > budget_s:  # the next one would not fit
                break
        return dataclasses.replace(self._state(self._share_last), fresh=fresh)

    @_port_errors
    def clear_line(self) -> None:
        """Take an answer still owed off the line, so the next instruction does not meet it."""
        self._take_answer()

    def _take_answer(self) -> None:
        """Read an answer still owed off the line (its bytes, unparsed, for :meth:`collect_state`),
        so that whatever is sent next does not meet it on the half-duplex bus, and the SDK's flush
        does not lose it."""
        if self._pending:
            length, self._pending = self._pending, 0
            self.port.setPacketTimeout((11 + length) * len(self._ids))  # a fresh timeout from now
            self._await_reply(self._answer_size(length))
            self._answers.append((_Received(bytes(self.port.readPort(1 << 16))), length))
            self.port.is_using = False  # as the SDK's own receive leaves it

    def _send(self, packet: bytes) -> int:
        self._on_line(len(packet))
        written: int = self.port.writePort(packet)
        return written

    def _on_line(self, size: int) -> None:
        """``size`` more bytes cross the line from now on (after what is already on it)."""
        self._line_free = max(time.monotonic(), self._line_free) + size * self.port.tx_time_per_byte / 1e3

    def _answer_size(self, length: int) -> int:
        """Bytes of the answer to a state read of ``length`` bytes a servo: one status packet
        (fast), or one per servo."""
        n = len(self._ids)
        return 8 + (length + 4) * n if self.fast_read else (11 + length) * n

    # ------------------------------------------------------------------------ state reads
    def _state(self, raw: list[tuple[int, float, bool]]) -> BusState:
        ticks = np.array([r[0] for r in raw], dtype=np.float64)
        positions = self._codec.from_ticks(ticks)
        velocities = self._codec.direction * np.array([r[1] for r in raw])
        errors = tuple(
            self._read(joint, "Hardware Error Status") if r[2] and joint.model.protocol == 2 else 0
            for joint, r in zip(self.robot.joints, raw, strict=True)
        )
        return BusState(time.monotonic(), positions, velocities, errors)

    def _read_x_state(self) -> list[tuple[int, float, bool]]:
        """Present Velocity and Present Position of every servo in one transaction; tried again
        until it is answered, ``retries`` times and for READ_PATIENCE_S at least (a line or a
        chain that stalls a moment answers late, all at once), the drains between tries growing."""
        began = time.monotonic()
        silent_every: set[int] | None = None  # ids missing from every answer that came
        attempt = 0
        while True:
            attempt += 1
            last = attempt >= self.retries and time.monotonic() - began >= READ_PATIENCE_S
            address = self._position_address - 4
            result = self.handler.syncReadTx(self.port, address, 8, self._ids, len(self._ids), self.fast_read)
            if result == COMM_SUCCESS:
                answer = self._x_receive(8)
                result = answer.result
                if answer.fields is not None:
                    if attempt > 1:
                        self._drain(1)  # an answer to an earlier attempt may still be on its way
                    return answer.fields
                if answer.silent:
                    heard = set(answer.silent)
                    silent_every = heard if silent_every is None else silent_every & heard
            if not last:
                self._drain(min(attempt, 2))
                continue
            instruction = "fast sync read" if self.fast_read else "sync read"
            waited = time.monotonic() - began
            # blame one servo only if it was missing from every answer while the others answered:
            # a line that stalls cuts answers short at random places
            if silent_every and result == COMM_RX_CORRUPT and len(silent_every) < len(self._ids):
                servo_id = min(silent_every)
                joint = self.robot.joints[self._ids.index(servo_id)].name
                raise CommError(
                    f"id {servo_id} (joint {joint}): no answer to the {instruction} after {attempt} attempt(s) over "
                    f"{waited:.2f} s, while the others answered; check its cable and power, then `motionkit scan`",
                    servo_id,
                    instruction,
                    attempt,
                )
            self._check(result, 0, None, instruction, attempt, waited)

    def _x_receive(self, length: int, port: Any = None) -> _Answer:
        """The answer to a state read of ``length`` bytes a servo just sent, from the line (or
        from ``port``, an answer already read off it)."""
        blocks, result, silent = self._receive_blocks(length, port)
        if blocks is None:
            return _Answer(None, result, silent)
        return _Answer([self._x_fields(data, error) for data, error in blocks], result)

    def _receive_blocks(
        self, length: int, port: Any = None
    ) -> tuple[list[tuple[bytes, int]] | None, int, tuple[int, ...]]:
        """The answer to a (fast) sync read of ``length`` bytes a servo: each servo's bytes and
        status error, in id order; or None, the SDK's result, and the ids missing from an answer
        that came short."""
        ids = self._ids
        port = self.port if port is None else port
        if self.fast_read:
            data, result, _ = self.handler.fastSyncReadRx(port, BROADCAST_ID, (length + 4) * len(ids))
            if result == COMM_SUCCESS and len(data) < (length + 4) * len(ids):
                # a short answer: each servo's block carries its id, so the missing ones are known
                heard = {data[k + 1] for k in range(0, len(data) - length - 3, length + 4)}
                return None, COMM_RX_CORRUPT, tuple(i for i in ids if i not in heard)
            if result != COMM_SUCCESS:
                return None, result, ()
            blocks = [data[k * (length + 4) : (k + 1) * (length + 4)] for k in range(len(ids))]
            if [b[1] for b in blocks] != ids:
                return None, COMM_RX_CORRUPT, ()  # not the answer asked for
            return [(bytes(b[2 : 2 + length]), b[0]) for b in blocks], result, ()
        out: list[tuple[bytes, int]] = []
        for servo_id in ids:
            data, result, error = self.handler.readRx(port, servo_id, length)
            if result != COMM_SUCCESS:
                return None, result, (servo_id,) if out else ()
            out.append((bytes(data), error))
        return out, COMM_SUCCESS, ()

    def _await_reply(self, size: int) -> None:
        """Wait until ``size`` bytes of answer are in (or the SDK's timeout is up): asleep until the
        answer is nearly due by wire time, then polling for at most ``2 * _POLL_S``, then asleep
        again. The SDK's own receive polls in a busy loop all along, which on a small machine
        takes the CPU from whoever is answering (the emulator); after this it finds the answer
        complete."""
        port = self.port
        due = self._line_free
        while (waiting := port.bytes_waiting()) < size:
            left_s = (port.packet_timeout - port.getTimeSinceStart()) / 1e3
            if left_s <= 0:
                return
            early = due - _POLL_S - time.monotonic()
            if -2 * _POLL_S < early <= 0:
                continue  # about due by wire time: poll, to take the answer the moment it lands
            nap = min(left_s, early) if early > 0 else left_s
            if waiting == 0:
                port.wait_for_bytes(nap)  # bytes that land end it
            else:  # part of it is in: the rest takes its wire time
                time.sleep(min(nap, (size - waiting) * port.tx_time_per_byte / 1e3))

    @staticmethod
    def _x_fields(data: bytes, error: int) -> tuple[int, float, bool]:
        """(Present Velocity and) Present Position, and the alert bit of the status error."""
        if len(data) == 4:
            return int.from_bytes(data, "little", signed=True), float("nan"), bool(error & 0x80)
        velocity = int.from_bytes(data[0:4], "little", signed=True) * X_VELOCITY_UNIT_RAD_S
        position = int.from_bytes(data[4:8], "little", signed=True)
        return position, velocity, bool(error & 0x80)

    def _read_p1_state(self, joint: Joint) -> tuple[int, float, bool]:
        """Present Position and Present Speed of one Protocol 1.0 servo (no sync read there)."""
        address = self._position_address
        data, error = self._retry(joint.id, "read", lambda: self.handler.readTxRx(self.port, joint.id, address, 4))
        position = data[0] | (data[1] << 8)
        speed = data[2] | (data[3] << 8)
        velocity = (speed & 0x3FF) * joint.model.speed_unit_rad_s * (-1 if speed & 0x400 else 1)
        if error & 0x7F:
            raise ServoError(f"joint {joint.name} (id {joint.id}): status error bits 0x{error:02x}", joint.id, error)
        return position, velocity, False


__all__ = ["DynamixelBus", "describe_hardware_error", "latency_timer_ms"]
