"""A chain of emulated servos: each with its control table and its physics; the instructions
it carries out are in :mod:`motionkit.emulator.instructions`, the faults it is asked to make in
:mod:`motionkit.emulator.faults`.

The chain knows nothing of ports or time-keeping: the server hands it each instruction packet
with the time it arrived and writes back what it returns, when it says to.
"""

from __future__ import annotations

import math

import numpy as np

from motionkit.bus.dynamixel.protocol import (
    AX_FIRMWARE,
    POSITION_MODE,
    PWM_FULL,
    X_FIRMWARE,
    X_VELOCITY_UNIT_RAD_S,
    register_for_baud,
)
from motionkit.bus.physics import ServoPhysics
from motionkit.emulator.faults import Faults, Reply
from motionkit.emulator.instructions import Instructions
from motionkit.emulator.registers import Registers
from motionkit.emulator.trace import decode
from motionkit.profiles.robot import Robot


class ServoChain(Instructions):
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
        default_firmware = X_FIRMWARE if self.protocol == 2 else AX_FIRMWARE
        self.registers = [Registers(j.model, j.id, firmware or default_firmware) for j in joints]
        served = register_for_baud(self.protocol, robot.baud)  # ValueError: a rate no servo runs at
        for regs in self.registers:
            regs.set("Baud Rate", served)
        self.host_baud: int | None = None  # the rate of the instruction being handled (None: heard by all)
        self._by_id: dict[int, int] | None = None
        self._heard: dict[int, int] = {}
        self.codec = robot.codec
        start = robot.neutral_rad if start_rad is None else np.asarray(start_rad, dtype=np.float64)
        self.rad_per_tick = self.codec.rad_per_tick
        self.physics = ServoPhysics([j.model.name for j in joints], self.rad_per_tick, self.codec.servo_rad(start))
        self.pending: dict[int, tuple[int, bytes]] = {}  # reg write: id -> (address, data)
        self.last_heard = np.zeros(len(joints))
        self.watchdog_tripped = np.zeros(len(joints), dtype=bool)
        self.raised: set[tuple[int, int, float]] = set()
        self.tripped_by_fault: set[tuple[int, float]] = set()
        self.alarms = [0] * len(joints)  # Protocol 1.0: error bits each status packet carries
        self.speed_units = np.array([regs.model.speed_unit_rad_s for regs in self.registers])  # per servo
        self.faulty = self.faults.from_s <= 0.0  # whether the timed faults act yet
        self.goal_name = "Goal Position"
        self.levels = [regs.get("Status Return Level") for regs in self.registers]
        self.published = False
        for k in range(len(joints)):
            self._apply_registers(k)
        self.sync(0.0)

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
        servo = float(joint.servo_rad(joint_rad)) if math.isfinite(joint_rad) else math.nan
        if not joint.model.min_rad <= servo <= joint.model.max_rad:  # NaN too: a hand cannot take it there
            low, high = (math.degrees(float(joint.joint_rad(v))) for v in (joint.model.min_rad, joint.model.max_rad))
            span = f"{min(low, high):g}..{max(low, high):g} deg"
            where = f"{math.degrees(joint_rad):g} deg"
            return f"id {servo_id}: {where} is beyond its servo's reach ({span}, joint {joint.name})"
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
        ticks = np.rint(self.codec.servo_ticks(physics.position)).astype(int).tolist()
        if self.protocol == 2:
            velocity = np.rint(physics.velocity / X_VELOCITY_UNIT_RAD_S).astype(int).tolist()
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
        # Protocol 1.0: speed and load as magnitude with a direction bit (bit 10 set: clockwise,
        # the negative direction); load in about 0.1 % of the maximum torque (e-manual AX-12A,
        # MX-28: "Present Speed", "Present Load")
        speed = np.minimum(1023, np.rint(np.abs(physics.velocity) / self.speed_units)).astype(int).tolist()
        backwards = (physics.velocity < 0).tolist()
        load = np.minimum(1023, np.rint(1000 * np.abs(physics.load))).astype(int).tolist()
        clockwise = (physics.load < 0).tolist()
        tick_ms = int(physics.t_s * 1000) % 32768
        for k, regs in enumerate(self.registers):
            regs.set("Present Position", max(regs.model.min_tick, min(regs.model.max_tick, ticks[k])))
            regs.set("Present Speed", speed[k] | (1024 if backwards[k] else 0))
            regs.set("Present Load", load[k] | (1024 if clockwise[k] else 0))
            regs.set("Moving", int(speed[k] > 0))
            if regs.has("Realtime Tick"):
                regs.set("Realtime Tick", tick_ms)

    def _one_turn(self, k: int) -> None:
        """Present Position back within one turn (0..4095), the goal shifted with it: what an X
        series servo does on Clear, on torque on in Position Control Mode, on entering that mode
        and on reboot (e-manual, "Present Position")."""
        turn = 2 * np.pi
        ticks = float(self.robot.joints[k].codec.servo_ticks(self.physics.position[k]))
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
            physics.goal_velocity[k] = regs.get("Goal Velocity", signed=True) * X_VELOCITY_UNIT_RAD_S
            physics.goal_pwm[k] = regs.get("Goal PWM", signed=True)
            physics.pwm_limit[k] = regs.get("PWM Limit")
        if on and not physics.torque_on[k]:
            if self.protocol == 2 and physics.mode[k] == POSITION_MODE:
                self._one_turn(k)
            # torque coming on holds the present position
            physics.goal[k] = physics.position[k]
            regs.set(self.goal_name, round(float(self.robot.joints[k].codec.servo_ticks(physics.position[k]))))
        elif regs.family == "AX":
            # compliance (e-manual AX-12A, "Compliance Margin/Slope"): the output rises from the
            # punch at the margin to full at the slope's end, modelled as a P gain reaching full
            # output over the slope (32 ticks, 9.4 deg, by default)
            slope = max(1.0, 0.5 * (regs.get("CW Compliance Slope") + regs.get("CCW Compliance Slope")))
            physics.kpp[k], physics.kpi[k], physics.kpd[k] = PWM_FULL / slope, 0.0, 0.0
        elif regs.family == "MX":
            # the MX series' PID in Protocol 1.0 (e-manual MX-28: Kp = P/8, Ki = I x 1000/2048,
            # Kd = D x 4/1000, on an output of 0..1023 where the X series' PWM is 0..885); the
            # integral and the rate are taken here per 1 ms controller period
            scale = PWM_FULL / 1023
            physics.kpp[k] = regs.get("P Gain") / 8 * scale
            physics.kpi[k] = regs.get("I Gain") * 1000 / 2048 * physics.STEP_S * scale
            physics.kpd[k] = regs.get("D Gain") * 4 / 1000 / physics.STEP_S * scale
        physics.torque_on[k] = on
        if on:
            physics.goal[k] = float(
                self.robot.joints[k].codec.servo_rad_of_ticks(regs.get(self.goal_name, signed=True))
            )

    def _faults_due(self, t_s: float) -> None:
        """Raise the hardware errors now due. A servo shuts down (drops its torque) only for the
        errors its Shutdown register names (e-manual, "Shutdown": X series default 52, the AX and
        MX series' 36: overheating and overload); the X series reports those in Hardware Error
        Status (and the status packets' alert bit), a Protocol 1.0 servo reports every error it
        has in the error byte of each status packet it sends."""
        for fault in self.faults.hardware_errors:
            servo_id, bits, at = fault
            if self.faults.from_s + at <= t_s and fault not in self.raised and servo_id in self.by_id:
                self.raised.add(fault)
                k = self.by_id[servo_id]
                regs = self.registers[k]
                shutdown = bits & regs.get("Shutdown")
                if self.protocol == 2 and shutdown:
                    regs.set("Hardware Error Status", regs.get("Hardware Error Status") | shutdown)
                elif self.protocol == 1:
                    self.alarms[k] |= bits
                if shutdown:
                    regs.set("Torque Enable", 0)
                    self.physics.torque_on[k] = False

    def _watchdogs(self, t_s: float) -> None:
        if self.protocol != 2:
            return
        due = set()  # the servos whose injected trip is due now (each trips once)
        for trip in self.faults.watchdog_trips:
            if self.faults.from_s + trip[1] <= t_s and trip not in self.tripped_by_fault and trip[0] in self.by_id:
                self.tripped_by_fault.add(trip)
                due.add(self.by_id[trip[0]])
        for k, regs in enumerate(self.registers):
            if not regs.has("Bus Watchdog"):
                continue
            period = regs.get("Bus Watchdog", signed=True)
            starved = t_s - self.last_heard[k] > period * 0.020 or k in due
            if period > 0 and self.physics.torque_on[k] and starved:
                regs.set("Bus Watchdog", -1)  # expired: the servo stops and refuses goals
                self.watchdog_tripped[k] = True
                self.physics.goal[k] = self.physics.position[k]
                self.physics.velocity[k] *= 0.0
                self.physics.goal_velocity[k] = 0.0
                self.physics.goal_pwm[k] = 0.0


__all__ = ["Faults", "Reply", "ServoChain", "decode"]
