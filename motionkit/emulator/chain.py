"""A chain of emulated servos: registers, instructions, status packets, physics and faults.

The chain knows nothing of ports or time-keeping: the server hands it each instruction packet
with the time it arrived and writes back what it returns, when it says to.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from motionkit.bus import wire
from motionkit.bus.physics import EXTENDED_MODE, POSITION_MODE, RPM, VELOCITY_UNIT, ServoPhysics
from motionkit.emulator.registers import (
    ACCESS_ERROR,
    ALERT,
    AX_FIRMWARE,
    DATA_LIMIT_ERROR,
    DATA_RANGE_ERROR,
    EXTENDED_GOAL,
    FIRMWARE,
    P1_ANGLE_LIMIT_BIT,
    P1_RANGE_BIT,
    RESULT_FAIL,
    UART_TOLERANCE,
    X_OPERATING_MODES,
    Registers,
    register_for_baud,
)
from motionkit.profiles.robot import Robot

CRC_ERROR = 3
INSTRUCTION_ERROR = 2
P1_CHECKSUM_BIT, P1_INSTRUCTION_BIT = 0x10, 0x40
FAST_READ_FIRMWARE = 45  # Fast Sync Read needs X series firmware v45 or later (e-manual, Protocol 2.0)
CLEAR_FIRMWARE = 42  # Clear: X series firmware v42 or later (e-manual, Protocol 2.0 "Clear")
RESET_ALL_BROADCAST_FIRMWARE = 42  # from v42 a broadcast Factory Reset 0xFF is ignored
CLEAR_MULTI_TURN = bytes([0x01, 0x44, 0x58, 0x4C, 0x22])  # Clear's option and fixed bytes
# Protocol 1.0 instructions an AX series servo carries out (e-manual, Protocol 1.0): no bulk read,
# no reboot; Reset (0x06) is Protocol 2.0's Factory Reset without an option
P1_INSTRUCTIONS = (wire.PING, wire.READ, wire.WRITE, wire.REG_WRITE, wire.ACTION, wire.FACTORY_RESET, wire.SYNC_WRITE_1)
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
    """The servos of one robot as one chain: each with its control table and its physics.

    A servo answers to its ID register at its Baud Rate register's rate: an instruction sent at
    another rate is noise to it (``handle``'s ``host_baud``). Both can be changed on the wire.
    """

    def __init__(
        self,
        robot: Robot,
        start_rad: list[float] | None = None,
        faults: Faults | None = None,
        firmware: int | None = None,
    ) -> None:
        self.robot = robot
        self.protocol = robot.protocol
        self.faults = faults or Faults()
        joints = robot.joints
        default_firmware = FIRMWARE if self.protocol == 2 else AX_FIRMWARE
        self.registers = [Registers(j.model, j.id, firmware or default_firmware) for j in joints]
        served = register_for_baud(self.protocol, robot.baud)  # ValueError: a rate no servo runs at
        for regs in self.registers:
            regs.set("Baud Rate", served)
        self.host_baud: int | None = None  # the rate of the instruction being handled (None: heard by all)
        self._by_id: dict[int, int] | None = None
        self._heard: dict[int, int] = {}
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
        for k in range(len(joints)):
            self._apply_registers(k)
        self.sync(0.0)

    # ------------------------------------------------------------------------ ids
    @property
    def by_id(self) -> dict[int, int]:
        """Servo index by ID register, whatever their rate (a hand, a timed fault)."""
        if self._by_id is None:
            self._by_id = {}
            for k, regs in enumerate(self.registers):
                self._by_id.setdefault(regs.get("ID"), k)
        return self._by_id

    @property
    def index(self) -> dict[int, int]:
        """Servo index by ID of the servos that hear the instruction being handled (as they were
        when it arrived: a new ID or rate counts from the next instruction on)."""
        return self._heard

    def _hearing(self, host_baud: int | None) -> dict[int, int]:
        """The servos whose rate is within the UART's tolerance of ``host_baud`` (None: all)."""
        if host_baud is None:
            return dict(self.by_id)
        return {
            i: k for i, k in self.by_id.items() if abs(self.registers[k].baud - host_baud) <= UART_TOLERANCE * host_baud
        }

    # -------------------------------------------------------------------- physics
    def move_by_hand(self, servo_id: int, joint_rad: float) -> str | None:
        """Pose a limp servo by hand: its joint to ``joint_rad``. None when done, else why not
        (an unknown id, or torque on: a servo holding its goal resists the hand)."""
        if servo_id not in self.by_id:
            return f"no servo with id {servo_id}"
        k = self.by_id[servo_id]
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
        """Simulate to ``t_s`` (a servo's controller runs whatever the line does)."""
        self._faults_due(t_s)
        self._watchdogs(t_s)
        before = self.physics.steps
        self.physics.advance_to(t_s)
        if self.physics.steps != before:
            self.published = False

    def publish(self) -> None:
        """Present values into the registers (before anything reads them)."""
        if self.published:
            return
        self.published = True
        physics = self.physics
        ticks = np.rint(self.zero + physics.position / self.rad_per_tick).astype(int).tolist()
        if self.protocol == 2:
            velocity = np.rint(physics.velocity / VELOCITY_UNIT).astype(int).tolist()
            load = np.rint(1000 * physics.load).astype(int).tolist()
            tick_ms = int(physics.t_s * 1000) % 32768
            for k, regs in enumerate(self.registers):
                regs.set("Present Position", ticks[k])
                regs.set("Present Velocity", velocity[k])
                if regs.has("Present Load"):  # the XL330 and others report Present Current instead
                    regs.set("Present Load", load[k])
                regs.set("Realtime Tick", tick_ms)
                regs.set("Moving", int(abs(velocity[k]) > regs.get("Moving Threshold")))
            return
        speed = np.minimum(1023, np.rint(np.abs(physics.velocity) / AX_SPEED_UNIT)).astype(int).tolist()
        backwards = (physics.velocity < 0).tolist()
        for k, regs in enumerate(self.registers):
            regs.set("Present Position", max(0, min(1023, ticks[k])))
            regs.set("Present Speed", speed[k] | (1024 if backwards[k] else 0))
            regs.set("Moving", int(speed[k] > 0))

    def _one_turn(self, k: int) -> None:
        """Present Position back within one turn (0..4095), the goal shifted with it: what an X
        series servo does on Clear, on torque on in Position Control Mode, on entering that mode
        and on reboot (e-manual, "Present Position")."""
        turn = 2 * np.pi
        ticks = self.zero[k] + self.physics.position[k] / self.rad_per_tick[k]
        shift = np.floor(ticks / 4096) * turn
        if shift:
            self.physics.position[k] -= shift
            self.physics.last_position[k] -= shift
            self.physics.goal[k] -= shift
            regs = self.registers[k]
            regs.set(self.goal_name, regs.get(self.goal_name, signed=True) - round(shift / turn) * 4096)
            self.published = False

    def _apply_registers(self, k: int) -> None:
        """What the control table now says, into the servo's physics."""
        regs = self.registers[k]
        physics = self.physics
        on = bool(regs.get("Torque Enable"))
        if self.protocol == 2:
            mode = regs.get("Operating Mode")
            if mode != physics.mode[k]:
                # a new mode resets the profile and Goal PWM (e-manual, "Operating Mode(11)")
                regs.set("Profile Velocity", 0)
                regs.set("Profile Acceleration", 0)
                regs.set("Goal PWM", regs.get("PWM Limit"))
                physics.mode[k] = mode
                if mode == POSITION_MODE:
                    self._one_turn(k)
            physics.kpp[k], physics.kpi[k], physics.kpd[k] = (
                regs.get("Position P Gain") / 128,
                regs.get("Position I Gain") / 65536,
                regs.get("Position D Gain") / 16,
            )
            physics.kvp[k], physics.kvi[k] = regs.get("Velocity P Gain") / 128, regs.get("Velocity I Gain") / 65536
            physics.goal_velocity[k] = regs.get("Goal Velocity", signed=True) * VELOCITY_UNIT
            physics.goal_pwm[k] = regs.get("Goal PWM", signed=True)
            physics.pwm_limit[k] = regs.get("PWM Limit")
        if on and not physics.torque_on[k]:
            if self.protocol == 2 and physics.mode[k] == POSITION_MODE:
                self._one_turn(k)
            # torque coming on holds the present position
            physics.goal[k] = physics.position[k]
            regs.set(self.goal_name, round(self.zero[k] + physics.position[k] / self.rad_per_tick[k]))
        physics.torque_on[k] = on
        if on:
            physics.goal[k] = (regs.get(self.goal_name, signed=True) - self.zero[k]) * self.rad_per_tick[k]

    def _faults_due(self, t_s: float) -> None:
        for fault in self.faults.hardware_errors:
            servo_id, bits, at = fault
            if self.faults.from_s + at <= t_s and fault not in self.raised and servo_id in self.by_id:
                self.raised.add(fault)
                k = self.by_id[servo_id]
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
                self.physics.goal_velocity[k] = 0.0
                self.physics.goal_pwm[k] = 0.0

    # ------------------------------------------------------------------- instructions
    def handle(self, packet: wire.Packet | wire.Corrupt, t_s: float, host_baud: int | None = None) -> list[Reply]:
        """Carry out one instruction packet that arrived at ``t_s``, sent at ``host_baud`` (None:
        every servo hears it); the status packets to send.

        The servos' physics is first brought up to ``t_s`` (from its last step, a handful of
        1 ms periods at most while the server keeps it running): present values are those of
        the last controller period, as on a real servo.
        """
        self.sync(t_s)
        self.host_baud = host_baud
        self._heard = self._hearing(host_baud)
        self.faulty = t_s >= self.faults.from_s
        self.now_s = t_s
        if isinstance(packet, wire.Corrupt):
            if packet.servo_id in self.index and self._speaks(packet.servo_id, wire.WRITE):
                return [self._status(packet.servo_id, error=CRC_ERROR if self.protocol == 2 else P1_CHECKSUM_BIT)]
            return []
        if packet.instruction in (wire.FAST_SYNC_READ, wire.FAST_BULK_READ) and any(
            r.get("Firmware Version") < FAST_READ_FIRMWARE for r in self.registers
        ):
            packet = wire.Packet(packet.protocol, packet.servo_id, 0xFF, packet.params)  # unknown to old firmware
        if packet.instruction == wire.CLEAR and any(r.get("Firmware Version") < CLEAR_FIRMWARE for r in self.registers):
            packet = wire.Packet(packet.protocol, packet.servo_id, 0xFF, packet.params)
        if packet.instruction in (wire.READ, wire.SYNC_READ, wire.FAST_SYNC_READ, wire.BULK_READ, wire.FAST_BULK_READ):
            self.publish()
        # a servo answers by the Status Return Level it had when the instruction arrived
        self.levels = [regs.get("Status Return Level") for regs in self.registers]
        index = self.index
        targets = [packet.servo_id] if packet.servo_id in index else list(index)
        for servo_id in targets:
            self.last_heard[index[servo_id]] = t_s
        handler = {
            wire.PING: self._ping,
            wire.READ: self._read,
            wire.WRITE: self._write,
            wire.REG_WRITE: self._reg_write,
            wire.ACTION: self._action,
            wire.FACTORY_RESET: self._factory_reset,
            wire.REBOOT: self._reboot,
            wire.CLEAR: self._clear,
            wire.SYNC_WRITE: self._sync_write,
            wire.SYNC_READ: self._sync_read,
            wire.FAST_SYNC_READ: self._fast_sync_read,
            wire.BULK_WRITE: self._bulk_write,
            wire.BULK_READ: self._bulk_read,
            wire.FAST_BULK_READ: self._fast_bulk_read,
        }.get(packet.instruction)
        if self.protocol == 1 and packet.instruction not in P1_INSTRUCTIONS:
            handler = None
        if handler is None:
            if packet.servo_id in index:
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
        index = self.index
        ids = [packet.servo_id] if packet.servo_id != wire.BROADCAST_ID else sorted(index)
        replies = []
        for order, servo_id in enumerate(ids):
            if servo_id not in index:
                continue
            regs = self.registers[index[servo_id]]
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

    def _range_error(self) -> int:
        return DATA_RANGE_ERROR if self.protocol == 2 else P1_RANGE_BIT

    def _read(self, packet: wire.Packet) -> list[Reply]:
        if packet.servo_id not in self.index:
            return []
        need = 4 if self.protocol == 2 else 2
        if len(packet.params) < need:
            return self._filter([self._status(packet.servo_id, error=self._range_error())], wire.READ)
        address, length = self._address_length(packet.params)
        data = self.registers[self.index[packet.servo_id]].read(address, length)
        if data is None:
            return self._filter([self._status(packet.servo_id, error=self._range_error())], wire.READ)
        return self._filter([self._status(packet.servo_id, data)], wire.READ)

    def _limits(self, k: int) -> Callable[[str, bytes], int]:
        """The goal limits of servo ``k``, as a judge of a field's new bytes (0: within them)."""
        regs = self.registers[k]

        def check(name: str, data: bytes) -> int:
            value = int.from_bytes(data, "little", signed=len(data) > 1 and self.protocol == 2)
            if self.protocol == 1:
                if name == "Goal Position" and not regs.get("CW Angle Limit") <= value <= regs.get("CCW Angle Limit"):
                    return DATA_LIMIT_ERROR  # the AX series' Angle Limit Error
                return 0
            if name == "Operating Mode" and value not in X_OPERATING_MODES:
                return DATA_RANGE_ERROR
            mode = regs.get("Operating Mode")
            if name == "Goal Position" and mode == POSITION_MODE:
                low, high = regs.get("Min Position Limit"), regs.get("Max Position Limit")
                return 0 if low <= value <= high else DATA_LIMIT_ERROR
            if name == "Goal Position" and mode == EXTENDED_MODE:
                return 0 if abs(value) <= EXTENDED_GOAL else DATA_RANGE_ERROR
            if name == "Goal Velocity":
                return 0 if abs(value) <= regs.get("Velocity Limit") else DATA_LIMIT_ERROR
            if name == "Goal PWM":
                return 0 if abs(value) <= regs.get("PWM Limit") else DATA_LIMIT_ERROR
            return 0

        return check

    def _store(self, servo_id: int, address: int, data: bytes) -> int:
        """Write into one servo's table as the servo would; returns the error (0: done): the
        Protocol 2.0 error number, or the Protocol 1.0 error bit."""
        k = self.index[servo_id]
        regs = self.registers[k]
        torque = bool(regs.get("Torque Enable")) and address != regs.field("Torque Enable")[0]
        error = 0
        if self.watchdog_tripped[k]:
            goal, _size = regs.field(self.goal_name)
            watchdog = regs.field("Bus Watchdog")[0] if regs.has("Bus Watchdog") else -1
            if address <= goal < address + len(data):
                error = DATA_RANGE_ERROR  # goals are refused until the watchdog is cleared
            elif address == watchdog and data[0] == 0:
                self.watchdog_tripped[k] = False
        before = (regs.get("ID"), regs.get("Baud Rate"))
        error = error or regs.try_write(address, data, torque, self._limits(k))
        if error:
            if self.protocol == 1:
                return P1_ANGLE_LIMIT_BIT if error == DATA_LIMIT_ERROR else P1_RANGE_BIT
            return error
        if (regs.get("ID"), regs.get("Baud Rate")) != before:
            self._by_id = None  # answers to a new id, or at a new rate, from the next instruction on
        self._apply_registers(k)
        return 0

    def _write(self, packet: wire.Packet) -> list[Reply]:
        if packet.servo_id not in self.index:
            return []
        split = 2 if self.protocol == 2 else 1
        address = int.from_bytes(packet.params[:split], "little")
        data = packet.params[split:]
        replies = [self._status(packet.servo_id)]  # the answer is from before a new id or rate
        error = self._store(packet.servo_id, address, data)
        if error:
            replies = [self._status(packet.servo_id, error=error)]
        return self._filter(replies, wire.WRITE)

    def _reg_write(self, packet: wire.Packet) -> list[Reply]:
        if packet.servo_id not in self.index:
            return []
        split = 2 if self.protocol == 2 else 1
        self.pending[packet.servo_id] = (int.from_bytes(packet.params[:split], "little"), packet.params[split:])
        regs = self.registers[self.index[packet.servo_id]]
        regs.set("Registered Instruction" if self.protocol == 2 else "Registered", 1)
        return self._filter([self._status(packet.servo_id)], wire.REG_WRITE)

    def _action(self, packet: wire.Packet) -> list[Reply]:
        index = self.index
        ids = [packet.servo_id] if packet.servo_id in index else [i for i in self.pending if i in index]
        for servo_id in ids:
            if servo_id in self.pending:
                address, data = self.pending.pop(servo_id)
                regs = self.registers[index[servo_id]]
                regs.set("Registered Instruction" if self.protocol == 2 else "Registered", 0)
                self._store(servo_id, address, data)
        if packet.servo_id in index:
            return self._filter([self._status(packet.servo_id)], wire.ACTION)
        return []

    def _factory_reset(self, packet: wire.Packet) -> list[Reply]:
        """Factory Reset: 0xFF everything, 0x01 all but the ID, 0x02 all but the ID and the baud
        rate (Protocol 2.0); everything on Protocol 1.0, which has no option. Broadcast with
        0xFF is ignored from firmware v42 on (e-manual, Protocol 2.0 "Factory Reset")."""
        option = packet.params[0] if self.protocol == 2 and packet.params else 0xFF
        broadcast = packet.servo_id == wire.BROADCAST_ID
        if self.protocol == 2 and option not in (0xFF, 0x01, 0x02):
            if broadcast or packet.servo_id not in self.index:
                return []
            return self._filter([self._status(packet.servo_id, error=DATA_RANGE_ERROR)], wire.WRITE)
        index = self.index
        ids = list(index) if broadcast else [packet.servo_id] if packet.servo_id in index else []
        if broadcast and option == 0xFF:
            ids = [i for i in ids if self.registers[index[i]].get("Firmware Version") < RESET_ALL_BROADCAST_FIRMWARE]
        replies = [] if broadcast else [self._status(i) for i in ids]
        for servo_id in ids:
            k = index[servo_id]
            self.registers[k].reset(keep_id=option in (0x01, 0x02), keep_baud=option == 0x02)
            self.physics.torque_on[k] = False
            self.pending.pop(servo_id, None)
            self.watchdog_tripped[k] = False
            self._apply_registers(k)
        self._by_id = None
        return self._filter(replies, wire.WRITE)

    def _reboot(self, packet: wire.Packet) -> list[Reply]:
        """Reboot: as after power-up, the RAM area back to its defaults (torque off, errors and
        the watchdog cleared), the EEPROM kept, Present Position within one turn."""
        if packet.servo_id not in self.index:
            return []
        k = self.index[packet.servo_id]
        regs = self.registers[k]
        eeprom = bytes(regs.memory[: regs.eeprom_end])
        regs.reset(keep_id=True, keep_baud=True)
        regs.memory[: regs.eeprom_end] = eeprom
        self.watchdog_tripped[k] = False
        self.physics.torque_on[k] = False
        self._apply_registers(k)
        self._one_turn(k)
        return self._filter([self._status(packet.servo_id)], wire.REBOOT)

    def _clear(self, packet: wire.Packet) -> list[Reply]:
        """Clear with 0x01 and the fixed bytes 44 58 4C 22: Present Position back within one turn,
        only while the servo stands still (else Result Fail; e-manual, Protocol 2.0 "Clear")."""
        index = self.index
        broadcast = packet.servo_id == wire.BROADCAST_ID
        ids = list(index) if broadcast else [i for i in (packet.servo_id,) if i in index]
        error = DATA_RANGE_ERROR if packet.params != CLEAR_MULTI_TURN else 0
        replies = []
        for servo_id in ids:
            k = index[servo_id]
            regs = self.registers[k]
            moving = abs(self.physics.velocity[k] / VELOCITY_UNIT) > regs.get("Moving Threshold")
            answer = error or (RESULT_FAIL if moving else 0)
            if not answer:
                self._one_turn(k)
            if not broadcast:
                replies.append(self._status(servo_id, error=answer))
        return self._filter(replies, wire.WRITE)

    def _sync_write(self, packet: wire.Packet) -> list[Reply]:
        head = 4 if self.protocol == 2 else 2
        address, length = self._address_length(packet.params)
        body = packet.params[head:]
        index = self.index
        for start in range(0, len(body) - length, length + 1):
            servo_id = body[start]
            if servo_id in index:
                self.last_heard[index[servo_id]] = self.now_s
                self._store(servo_id, address, body[start + 1 : start + 1 + length])
        return []

    def _listed(self, packet: wire.Packet) -> tuple[int, int, list[int]]:
        address, length = self._address_length(packet.params)
        return address, length, [i for i in packet.params[4:] if i in self.index]

    def _answer_after(self, order: int, size: int) -> float:
        """Seconds a servo listed ``order``-th waits for those before it, each answering ``size``
        bytes, at the rate the instruction came at."""
        return order * size * 10 / (self.host_baud or self.robot.baud)

    def _sync_read(self, packet: wire.Packet) -> list[Reply]:
        address, length, ids = self._listed(packet)
        replies = []
        for order, servo_id in enumerate(ids):
            data = self.registers[self.index[servo_id]].read(address, length) or b""
            # each servo waits for the ones listed before it to finish answering
            delay = self._delay(servo_id) + self._answer_after(order, len(data) + 11)
            replies.append(self._status(servo_id, data, delay_s=delay))
        return self._filter(replies, wire.SYNC_READ)

    def _fast_sync_read(self, packet: wire.Packet) -> list[Reply]:
        address, length, ids = self._listed(packet)
        return self._fast_answer([(i, address, length) for i in ids])

    def _fast_answer(self, asked: list[tuple[int, int, int]]) -> list[Reply]:
        """One status packet for all (Fast Sync Read, Fast Bulk Read): per servo its error, id,
        data and the CRC so far."""
        asked = [a for a in asked if self._speaks(a[0], wire.FAST_SYNC_READ)]
        if not asked:
            return []
        total = 1 + sum(length + 4 for _, _, length in asked)
        out = bytearray(wire.HEADER2 + bytes([wire.BROADCAST_ID]) + total.to_bytes(2, "little") + bytes([wire.STATUS]))
        crc, done = 0, 0
        for servo_id, address, length in asked:
            out.append(self._error_byte(servo_id, 0))
            out.append(servo_id)
            out += self.registers[self.index[servo_id]].read(address, length) or bytes(length)
            crc, done = wire.crc16(out[done:], crc), len(out)  # the CRC so far, carried on
            out += crc.to_bytes(2, "little")
        reply = Reply(asked[0][0], self._delay(asked[0][0]), bytes(out))
        return self._filter([reply], wire.READ)

    def _bulk_entries(self, packet: wire.Packet) -> list[tuple[int, int, int]]:
        body = packet.params
        entries = []
        for at in range(0, len(body) - 4, 5):
            servo_id = body[at]
            address = int.from_bytes(body[at + 1 : at + 3], "little")
            length = int.from_bytes(body[at + 3 : at + 5], "little")
            if servo_id in self.index:
                entries.append((servo_id, address, length))
        return entries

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
        replies = []
        for order, (servo_id, address, length) in enumerate(self._bulk_entries(packet)):
            data = self.registers[self.index[servo_id]].read(address, length) or b""
            delay = self._delay(servo_id) + self._answer_after(order, len(data) + 11)
            replies.append(self._status(servo_id, data, delay_s=delay))
        return self._filter(replies, wire.BULK_READ)

    def _fast_bulk_read(self, packet: wire.Packet) -> list[Reply]:
        return self._fast_answer(self._bulk_entries(packet))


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
