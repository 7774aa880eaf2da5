"""A chain of emulated servos: registers, instructions, status packets, physics and faults.

The chain knows nothing of ports or time-keeping: the server hands it each instruction packet
with the time it arrived and writes back what it returns, when it says to.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

import numpy as np

from motionkit.bus import wire
from motionkit.bus.physics import RPM, ServoPhysics
from motionkit.emulator.registers import ACCESS_ERROR, ALERT, DATA_RANGE_ERROR, Registers
from motionkit.profiles.robot import Robot

CRC_ERROR = 3
INSTRUCTION_ERROR = 2
P1_CHECKSUM_BIT, P1_INSTRUCTION_BIT, P1_RANGE_BIT = 0x10, 0x40, 0x08
FAST_READ_FIRMWARE = 45  # Fast Sync Read needs X series firmware v45 or later (e-manual, Protocol 2.0)
X_VELOCITY_UNIT = 0.229 * RPM  # rad/s per unit of Present Velocity (e-manual, X series)
AX_SPEED_UNIT = 0.111 * RPM  # rad/s per unit of Present Speed (e-manual, AX-12A)


@dataclass
class Faults:
    """Faults to inject. Dropped, corrupted and late replies and silent ids act from ``from_s``
    (the emulator's time) on; ``hardware_errors`` are (servo id, error bits, seconds after
    ``from_s``) to raise. A late reply comes ``late_s`` after it was due: past the host's timeout,
    it meets the host's next instruction (as a servo, or a machine, that stalls would)."""

    drop_fraction: float = 0.0
    corrupt_fraction: float = 0.0
    silent_ids: frozenset[int] = frozenset()
    hardware_errors: tuple[tuple[int, int, float], ...] = ()
    seed: int = 0
    from_s: float = 0.0
    late_fraction: float = 0.0
    late_s: float = 0.05
    rng: random.Random = field(init=False)

    def __post_init__(self) -> None:
        self.rng = random.Random(self.seed)


@dataclass(frozen=True)
class Reply:
    """A status packet to send ``delay_s`` after the instruction has fully arrived."""

    servo_id: int
    delay_s: float
    data: bytes


class ServoChain:
    def __init__(
        self, robot: Robot, start_rad: list[float] | None = None, faults: Faults | None = None, firmware: int = 52
    ) -> None:
        self.robot = robot
        self.protocol = robot.protocol
        self.faults = faults or Faults()
        joints = robot.joints
        self.index = {j.id: k for k, j in enumerate(joints)}
        self.registers = [Registers(j.model, j.id, firmware) for j in joints]
        start = start_rad or [0.0 if j.min_rad <= 0.0 <= j.max_rad else 0.5 * (j.min_rad + j.max_rad) for j in joints]
        servo = np.array([float(j.servo_rad(q)) for j, q in zip(joints, start, strict=True)])
        self.rad_per_tick = np.array([j.model.rad_per_tick for j in joints])
        self.zero = np.array([j.model.zero_tick for j in joints])
        self.physics = ServoPhysics([j.model.name for j in joints], self.rad_per_tick, servo)
        self.pending: dict[int, tuple[int, bytes]] = {}  # reg write: id -> (address, data)
        self.last_heard = np.zeros(len(joints))
        self.watchdog_tripped = np.zeros(len(joints), dtype=bool)
        self.raised: set[tuple[int, int, float]] = set()
        self.faulty = self.faults.from_s <= 0.0  # whether the timed faults act yet
        self.goal_name = "Goal Position"
        self.levels = [regs.get("Status Return Level") for regs in self.registers]
        self.published = False
        self.sync(0.0)

    # -------------------------------------------------------------------- physics
    def move_by_hand(self, servo_id: int, joint_rad: float) -> str | None:
        """Pose a limp servo by hand: its joint to ``joint_rad``. None when done, else why not
        (an unknown id, or torque on: a servo holding its goal resists the hand)."""
        if servo_id not in self.index:
            return f"no servo with id {servo_id}"
        k = self.index[servo_id]
        if self.physics.torque_on[k]:
            return f"id {servo_id} resists: its torque is on"
        joint = self.robot.joints[k]
        self.physics.position[k] = float(joint.servo_rad(joint_rad))
        self.physics.velocity[k] = 0.0
        self.physics.last_position[k] = self.physics.position[k]
        self.published = False
        return None

    def arm_faults(self, t_s: float) -> None:
        """The timed faults begin at ``t_s`` (instead of ``Faults.from_s``)."""
        self.faults.from_s = t_s
        self.faulty = False  # until the next instruction's time says otherwise

    def sync(self, t_s: float) -> None:
        """Simulate to ``t_s``."""
        self._faults_due(t_s)
        self._watchdogs(t_s)
        self.physics.advance_to(t_s)
        self.published = False

    def publish(self) -> None:
        """Present values into the registers (before anything reads them)."""
        if self.published:
            return
        self.published = True
        physics = self.physics
        ticks = np.rint(self.zero + physics.position / self.rad_per_tick).astype(int).tolist()
        moving = (np.abs(physics.velocity) > 0.02).tolist()
        if self.protocol == 2:
            velocity = np.rint(physics.velocity / X_VELOCITY_UNIT).astype(int).tolist()
            load = np.rint(1000 * physics.load).astype(int).tolist()
            tick_ms = int(physics.t_s * 1000) % 32768
            for k, regs in enumerate(self.registers):
                regs.set("Present Position", ticks[k])
                regs.set("Present Velocity", velocity[k])
                if regs.has("Present Load"):  # the XL330 and others report Present Current instead
                    regs.set("Present Load", load[k])
                regs.set("Realtime Tick", tick_ms)
                regs.set("Moving", int(moving[k]))
            return
        speed = np.minimum(1023, np.rint(np.abs(physics.velocity) / AX_SPEED_UNIT)).astype(int).tolist()
        backwards = (physics.velocity < 0).tolist()
        for k, regs in enumerate(self.registers):
            regs.set("Present Position", max(0, min(1023, ticks[k])))
            regs.set("Present Speed", speed[k] | (1024 if backwards[k] else 0))
            regs.set("Moving", int(moving[k]))

    def _apply_registers(self, k: int) -> None:
        regs = self.registers[k]
        on = bool(regs.get("Torque Enable"))
        if on and not self.physics.torque_on[k]:
            # torque coming on holds the present position
            self.physics.goal[k] = self.physics.position[k]
            ticks = round(self.zero[k] + self.physics.position[k] / self.rad_per_tick[k])
            regs.set(self.goal_name, ticks)
        self.physics.torque_on[k] = on
        if on:
            self.physics.goal[k] = (regs.get(self.goal_name) - self.zero[k]) * self.rad_per_tick[k]

    def _faults_due(self, t_s: float) -> None:
        for fault in self.faults.hardware_errors:
            servo_id, bits, at = fault
            if self.faults.from_s + at <= t_s and fault not in self.raised and servo_id in self.index:
                self.raised.add(fault)
                k = self.index[servo_id]
                regs = self.registers[k]
                name = "Hardware Error Status" if self.protocol == 2 else None
                if name:
                    regs.set(name, regs.get(name) | bits)
                regs.set("Torque Enable", 0)  # shutdown: the servo drops its torque
                self.physics.torque_on[k] = False

    def _watchdogs(self, t_s: float) -> None:
        if self.protocol != 2:
            return
        for k, regs in enumerate(self.registers):
            if not regs.has("Bus Watchdog"):
                continue
            period = regs.get("Bus Watchdog", signed=True)
            if period > 0 and self.physics.torque_on[k] and t_s - self.last_heard[k] > period * 0.020:
                regs.set("Bus Watchdog", -1)  # expired: the servo stops and refuses goals
                self.watchdog_tripped[k] = True
                self.physics.goal[k] = self.physics.position[k]
                self.physics.velocity[k] *= 0.0

    # ------------------------------------------------------------------- instructions
    def handle(self, packet: wire.Packet | wire.Corrupt, t_s: float) -> list[Reply]:
        """Carry out one instruction packet that arrived at ``t_s``; the status packets to send.

        Physics is not advanced here (the server does that when the line is quiet, off the reply
        path): present values are those of the last controller period, as on a real servo.
        """
        self._faults_due(t_s)
        self._watchdogs(t_s)
        self.faulty = t_s >= self.faults.from_s
        if isinstance(packet, wire.Corrupt):
            if packet.servo_id in self.index and self._speaks(packet.servo_id, wire.WRITE):
                return [self._status(packet.servo_id, error=CRC_ERROR if self.protocol == 2 else P1_CHECKSUM_BIT)]
            return []
        if packet.instruction == wire.FAST_SYNC_READ and any(
            r.get("Firmware Version") < FAST_READ_FIRMWARE for r in self.registers
        ):
            packet = wire.Packet(packet.protocol, packet.servo_id, 0xFF, packet.params)  # unknown to old firmware
        if packet.instruction in (wire.READ, wire.SYNC_READ, wire.FAST_SYNC_READ, wire.BULK_READ):
            self.publish()
        # a servo answers by the Status Return Level it had when the instruction arrived
        self.levels = [regs.get("Status Return Level") for regs in self.registers]
        targets = [packet.servo_id] if packet.servo_id in self.index else list(self.index)
        for servo_id in targets:
            self.last_heard[self.index[servo_id]] = t_s
        handler = {
            wire.PING: self._ping,
            wire.READ: self._read,
            wire.WRITE: self._write,
            wire.REG_WRITE: self._reg_write,
            wire.ACTION: self._action,
            wire.REBOOT: self._reboot,
            wire.SYNC_WRITE: self._sync_write,
            wire.SYNC_READ: self._sync_read,
            wire.FAST_SYNC_READ: self._fast_sync_read,
            wire.BULK_WRITE: self._bulk_write,
            wire.BULK_READ: self._bulk_read,
        }.get(packet.instruction)
        if self.protocol == 1 and packet.instruction not in (
            wire.PING,
            wire.READ,
            wire.WRITE,
            wire.REG_WRITE,
            wire.ACTION,
            wire.SYNC_WRITE_1,
        ):
            handler = None
        if handler is None:
            if packet.servo_id in self.index:
                bit = INSTRUCTION_ERROR if self.protocol == 2 else P1_INSTRUCTION_BIT
                return self._filter([self._status(packet.servo_id, error=bit)], wire.WRITE)
            return []
        return handler(packet)

    def _speaks(self, servo_id: int, instruction: int) -> bool:
        """Status Return Level: 0 answers only ping, 1 ping and read, 2 everything."""
        if self.faulty and servo_id in self.faults.silent_ids:
            return False
        level = self.levels[self.index[servo_id]]
        if instruction == wire.PING:
            return True
        if instruction in (wire.READ, wire.SYNC_READ, wire.FAST_SYNC_READ, wire.BULK_READ):
            return level >= 1
        return level >= 2

    def _filter(self, replies: list[Reply], instruction: int) -> list[Reply]:
        kept = []
        for reply in replies:
            if not self._speaks(reply.servo_id, instruction):
                continue
            if self._happens(self.faults.drop_fraction):
                continue
            data = reply.data
            if self._happens(self.faults.corrupt_fraction):
                data = data[:-1] + bytes([data[-1] ^ 0x5A])
            delay = reply.delay_s
            if self._happens(self.faults.late_fraction):
                delay += self.faults.late_s
            kept.append(Reply(reply.servo_id, delay, data))
        return kept

    def _happens(self, fraction: float) -> bool:
        """Whether a fault that strikes ``fraction`` of replies strikes this one (a draw from the
        seeded generator only where the fault is asked for, so each fault's draws are its own)."""
        return self.faulty and fraction > 0 and self.faults.rng.random() < fraction

    def _delay(self, servo_id: int) -> float:
        return self.registers[self.index[servo_id]].get("Return Delay Time") * 2e-6

    def _error_byte(self, servo_id: int, error: int) -> int:
        regs = self.registers[self.index[servo_id]]
        if self.protocol == 2:
            return error | (ALERT if regs.get("Hardware Error Status") else 0)
        return error

    def _status(self, servo_id: int, params: bytes = b"", error: int = 0, delay_s: float | None = None) -> Reply:
        code = self._error_byte(servo_id, error)
        data = (
            wire.packet2(servo_id, wire.STATUS, params, error=code)
            if self.protocol == 2
            else wire.packet1(servo_id, 0, params, error=code)
        )
        return Reply(servo_id, self._delay(servo_id) if delay_s is None else delay_s, data)

    def _ping(self, packet: wire.Packet) -> list[Reply]:
        ids = [packet.servo_id] if packet.servo_id != wire.BROADCAST_ID else sorted(self.index)
        replies = []
        for order, servo_id in enumerate(ids):
            if servo_id not in self.index:
                continue
            regs = self.registers[self.index[servo_id]]
            params = b""
            if self.protocol == 2:
                params = regs.get("Model Number").to_bytes(2, "little") + bytes([regs.get("Firmware Version")])
            # a broadcast ping is answered in id order, each after the one before
            delay = self._delay(servo_id) + order * 3e-4 if packet.servo_id == wire.BROADCAST_ID else None
            replies.append(self._status(servo_id, params, delay_s=delay))
        return self._filter(replies, wire.PING)

    def _address_length(self, params: bytes, offset: int = 0) -> tuple[int, int]:
        if self.protocol == 2:
            return int.from_bytes(params[offset : offset + 2], "little"), int.from_bytes(
                params[offset + 2 : offset + 4], "little"
            )
        return params[offset], params[offset + 1]

    def _read(self, packet: wire.Packet) -> list[Reply]:
        if packet.servo_id not in self.index:
            return []
        need = 4 if self.protocol == 2 else 2
        if len(packet.params) < need:
            return self._filter(
                [self._status(packet.servo_id, error=DATA_RANGE_ERROR if self.protocol == 2 else P1_RANGE_BIT)],
                wire.READ,
            )
        address, length = self._address_length(packet.params)
        data = self.registers[self.index[packet.servo_id]].read(address, length)
        if data is None:
            return self._filter(
                [self._status(packet.servo_id, error=DATA_RANGE_ERROR if self.protocol == 2 else P1_RANGE_BIT)],
                wire.READ,
            )
        return self._filter([self._status(packet.servo_id, data)], wire.READ)

    def _store(self, servo_id: int, address: int, data: bytes) -> int:
        """Write into one servo's table, enforcing access; returns the error number (0: done)."""
        k = self.index[servo_id]
        regs = self.registers[k]
        error = regs.writable(
            address, len(data), bool(regs.get("Torque Enable")) and address != regs.field("Torque Enable")[0]
        )
        if not error and self.watchdog_tripped[k]:
            goal, _size = regs.field(self.goal_name)
            watchdog = regs.field("Bus Watchdog")[0] if regs.has("Bus Watchdog") else -1
            if address <= goal < address + len(data):
                error = DATA_RANGE_ERROR  # goals are refused until the watchdog is cleared
            if address == watchdog and data[0] == 0:
                self.watchdog_tripped[k] = False
        if error:
            return error if self.protocol == 2 else P1_RANGE_BIT
        regs.write(address, data)
        self._apply_registers(k)
        return 0

    def _write(self, packet: wire.Packet) -> list[Reply]:
        if packet.servo_id not in self.index:
            return []
        address = int.from_bytes(packet.params[:2], "little") if self.protocol == 2 else packet.params[0]
        data = packet.params[2:] if self.protocol == 2 else packet.params[1:]
        error = self._store(packet.servo_id, address, data)
        return self._filter([self._status(packet.servo_id, error=error)], wire.WRITE)

    def _reg_write(self, packet: wire.Packet) -> list[Reply]:
        if packet.servo_id not in self.index:
            return []
        split = 2 if self.protocol == 2 else 1
        self.pending[packet.servo_id] = (int.from_bytes(packet.params[:split], "little"), packet.params[split:])
        regs = self.registers[self.index[packet.servo_id]]
        regs.set("Registered Instruction" if self.protocol == 2 else "Registered", 1)
        return self._filter([self._status(packet.servo_id)], wire.REG_WRITE)

    def _action(self, packet: wire.Packet) -> list[Reply]:
        ids = [packet.servo_id] if packet.servo_id in self.index else list(self.pending)
        for servo_id in ids:
            if servo_id in self.pending:
                address, data = self.pending.pop(servo_id)
                self._store(servo_id, address, data)
                regs = self.registers[self.index[servo_id]]
                regs.set("Registered Instruction" if self.protocol == 2 else "Registered", 0)
        if packet.servo_id in self.index:
            return self._filter([self._status(packet.servo_id)], wire.ACTION)
        return []

    def _reboot(self, packet: wire.Packet) -> list[Reply]:
        if packet.servo_id not in self.index:
            return []
        k = self.index[packet.servo_id]
        regs = self.registers[k]
        regs.set("Hardware Error Status", 0)
        regs.set("Torque Enable", 0)
        if regs.has("Bus Watchdog"):
            regs.set("Bus Watchdog", 0)
        self.watchdog_tripped[k] = False
        self.physics.torque_on[k] = False
        return self._filter([self._status(packet.servo_id)], wire.REBOOT)

    def _sync_write(self, packet: wire.Packet) -> list[Reply]:
        head = 4 if self.protocol == 2 else 2
        address, length = self._address_length(packet.params)
        body = packet.params[head:]
        for start in range(0, len(body) - length, length + 1):
            servo_id = body[start]
            if servo_id in self.index:
                self.last_heard[self.index[servo_id]] = self.physics.t_s
                self._store(servo_id, address, body[start + 1 : start + 1 + length])
        return []

    def _listed(self, packet: wire.Packet) -> tuple[int, int, list[int]]:
        address, length = self._address_length(packet.params)
        return address, length, [i for i in packet.params[4:] if i in self.index]

    def _sync_read(self, packet: wire.Packet) -> list[Reply]:
        address, length, ids = self._listed(packet)
        replies = []
        for order, servo_id in enumerate(ids):
            data = self.registers[self.index[servo_id]].read(address, length) or b""
            # each servo waits for the ones listed before it to finish answering
            delay = self._delay(servo_id) + order * (len(data) + 11) * 10 / self.robot.baud
            replies.append(self._status(servo_id, data, delay_s=delay))
        return self._filter(replies, wire.SYNC_READ)

    def _fast_sync_read(self, packet: wire.Packet) -> list[Reply]:
        """One status packet for all: per servo its error, id, data and a running CRC."""
        address, length, ids = self._listed(packet)
        ids = [i for i in ids if self._speaks(i, wire.FAST_SYNC_READ)]
        if not ids:
            return []
        total = 1 + len(ids) * (length + 4)
        out = bytearray(wire.HEADER2 + bytes([wire.BROADCAST_ID]) + total.to_bytes(2, "little") + bytes([wire.STATUS]))
        crc, done = 0, 0
        for servo_id in ids:
            out.append(self._error_byte(servo_id, 0))
            out.append(servo_id)
            out += self.registers[self.index[servo_id]].read(address, length) or bytes(length)
            crc, done = wire.crc16(out[done:], crc), len(out)  # the CRC so far, carried on
            out += crc.to_bytes(2, "little")
        reply = Reply(ids[0], self._delay(ids[0]), bytes(out))
        kept = self._filter([reply], wire.READ)
        return kept

    def _bulk_write(self, packet: wire.Packet) -> list[Reply]:
        body, at = packet.params, 0
        while at + 5 <= len(body):
            servo_id = body[at]
            address, length = (
                int.from_bytes(body[at + 1 : at + 3], "little"),
                int.from_bytes(body[at + 3 : at + 5], "little"),
            )
            if servo_id in self.index:
                self._store(servo_id, address, body[at + 5 : at + 5 + length])
            at += 5 + length
        return []

    def _bulk_read(self, packet: wire.Packet) -> list[Reply]:
        body, replies = packet.params, []
        for order, at in enumerate(range(0, len(body) - 4, 5)):
            servo_id = body[at]
            address, length = (
                int.from_bytes(body[at + 1 : at + 3], "little"),
                int.from_bytes(body[at + 3 : at + 5], "little"),
            )
            if servo_id in self.index:
                data = self.registers[self.index[servo_id]].read(address, length) or b""
                delay = self._delay(servo_id) + order * (len(data) + 11) * 10 / self.robot.baud
                replies.append(self._status(servo_id, data, delay_s=delay))
        return self._filter(replies, wire.BULK_READ)


def decode(packet: wire.Packet | wire.Corrupt, protocol: int) -> dict[str, object]:
    """A trace record's fields for one instruction packet."""
    if isinstance(packet, wire.Corrupt):
        return {"corrupt": True, "id": packet.servo_id, "raw": packet.raw.hex()}
    record: dict[str, object] = {
        "id": packet.servo_id,
        "instruction": wire.INSTRUCTION_NAMES.get(packet.instruction, f"0x{packet.instruction:02x}"),
    }
    params = packet.params
    if packet.instruction == wire.SYNC_WRITE and len(params) >= (4 if protocol == 2 else 2):
        head = 4 if protocol == 2 else 2
        address = int.from_bytes(params[:2], "little") if protocol == 2 else params[0]
        length = int.from_bytes(params[2:4], "little") if protocol == 2 else params[1]
        values = {}
        for at in range(head, len(params) - length, length + 1):
            values[str(params[at])] = int.from_bytes(params[at + 1 : at + 1 + length], "little", signed=length == 4)
        record.update({"address": address, "length": length, "values": values})
    elif packet.instruction == wire.WRITE and params:
        split = 2 if protocol == 2 else 1
        record.update({"address": int.from_bytes(params[:split], "little"), "data": params[split:].hex()})
    elif params:
        record["params"] = params.hex()
    return record


def wire_time_s(size: int, baud: int) -> float:
    """Time ``size`` bytes take on the line: 10 bits a byte (start, 8 data, stop)."""
    return size * 10 / baud if baud > 0 else 0.0


__all__ = ["ACCESS_ERROR", "Faults", "Reply", "ServoChain", "decode", "wire_time_s"]
