"""A servo model: the X series position controller driving a DC motor through its gearbox.

Per servo: the position PID of the X series as the ROBOTIS e-manual defines it
(``KPP = P/128``, ``KPI = I/65536``, ``KPD = D/16``, error in encoder pulses, output in PWM
units where 885 is 100 %; the D term acts on the measured speed), saturated by the PWM limit;
then a motor whose torque at the output falls linearly from the stall torque to zero at the
no-load speed (the datasheet's two points, scaled by the PWM duty), driving an inertia against
viscous and Coulomb friction. Fixed-step integration at 1 kHz (the controller's own rate),
vectorised over servos.

Datasheet figures are cited per model; inertia and friction are not in the datasheets and are
estimates (a rotor of about 1e-7 kg m^2 seen through the gear ratio squared, plus a light link).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from motionkit.bus.dynamixel.protocol import (
    EXTENDED_MODE,
    POSITION_MODE,
    PWM_FULL,
    PWM_MODE,
    RPM,
    VELOCITY_MODE,
)
from motionkit.bus.dynamixel.protocol import X_VELOCITY_UNIT_RAD_S as VELOCITY_UNIT
from motionkit.curve import FloatArray
from motionkit.errors import InputError


@dataclass(frozen=True)
class MotorSpec:
    """One model's motor: datasheet stall torque and no-load speed, estimated inertia and friction, PID defaults."""

    stall_torque_nm: float
    no_load_speed_rad_s: float
    supply_v: float
    inertia_kg_m2: float  # estimate, at the output shaft
    viscous_nm_s: float  # estimate
    coulomb_nm: float  # estimate
    gains: tuple[int, int, int]  # Position P, I, D register defaults
    source: str


MOTORS = {
    "XL430-W250": MotorSpec(
        1.5,
        61 * RPM,
        12.0,
        4e-3,
        2e-3,
        0.01,
        (640, 0, 4000),
        "e-manual XL430-W250: 1.5 N.m stall, 61 rev/min no load at 12 V; gear ratio 258.5; gains 640/0/4000",
    ),
    "XM430-W350": MotorSpec(
        4.1,
        46 * RPM,
        12.0,
        1.2e-2,
        4e-3,
        0.02,
        (800, 0, 0),
        "e-manual XM430-W350: 4.1 N.m stall, 46 rev/min no load at 12 V; gear ratio 353.5; gains 800/0/0",
    ),
    "XL330-M288": MotorSpec(
        0.52,
        103 * RPM,
        5.0,
        1e-3,
        5e-4,
        0.005,
        (400, 0, 0),
        "e-manual XL330-M288: 0.52 N.m stall, 103 rev/min no load at 5 V; gear ratio 288.4; gains 400/0/0",
    ),
    "AX-12A": MotorSpec(
        1.5,
        59 * RPM,
        12.0,
        4e-3,
        2e-3,
        0.01,
        (640, 0, 0),
        "e-manual AX-12A: 1.5 N.m stall, 59 rev/min no load at 12 V; its compliance control is modelled as P",
    ),
    "AX-18A": MotorSpec(
        1.8,
        97 * RPM,
        12.0,
        4e-3,
        2e-3,
        0.01,
        (640, 0, 0),
        "e-manual AX-18A: 1.8 N.m stall, 97 rev/min no load at 12 V; compliance modelled as P",
    ),
    "AX-12W": MotorSpec(
        0.2,
        470 * RPM,
        12.0,
        5e-4,
        2e-4,
        0.002,
        (160, 0, 0),
        "e-manual AX-12W: 0.2 N.m stall, 470 rev/min no load at 12 V (a wheel servo); compliance modelled as P",
    ),
    # The MX series: the same motors in Protocol 1.0 and 2.0 firmware; gains are MX(2.0)'s
    # defaults (in Protocol 1.0 the servo's own P, I, D registers set them, see the emulator)
    "MX-28": MotorSpec(
        2.5,
        55 * RPM,
        12.0,
        6e-3,
        3e-3,
        0.015,
        (850, 0, 0),
        "e-manual MX-28: 2.5 N.m stall, 55 rev/min no load at 12 V; gear ratio 193; MX-28(2.0) gains 850/0/0",
    ),
    "MX-64": MotorSpec(
        6.0,
        63 * RPM,
        12.0,
        1.5e-2,
        6e-3,
        0.03,
        (850, 0, 0),
        "e-manual MX-64: 6.0 N.m stall, 63 rev/min no load at 12 V; gear ratio 200; MX-64(2.0) gains 850/0/0",
    ),
    "MX-106": MotorSpec(
        8.4,
        45 * RPM,
        12.0,
        2.2e-2,
        8e-3,
        0.04,
        (850, 0, 0),
        "e-manual MX-106: 8.4 N.m stall, 45 rev/min no load at 12 V; gear ratio 225; MX-106(2.0) gains 850/0/0",
    ),
}


def motor_for(model: str) -> MotorSpec:
    """The model's spec (an MX servo's in either firmware); an unlisted model is modelled as the
    XL430-W250 it most resembles."""
    return MOTORS.get(model.removesuffix("-P1"), MOTORS["XL430-W250"])


DEFAULT_SPEED_SHARE = 0.85  # a velocity limit's default: this share of the no-load speed


def default_velocity_limit_deg_s(model: str) -> float | None:
    """:data:`DEFAULT_SPEED_SHARE` of the model's datasheet no-load speed, deg/s (None: no
    datasheet figure is known for it)."""
    spec = MOTORS.get(model.removesuffix("-P1"))
    return None if spec is None else math.degrees(spec.no_load_speed_rad_s) * DEFAULT_SPEED_SHARE


def velocity_cap(given_deg_s: float | None) -> Callable[[str], float]:
    """A joint's velocity limit by its servo model, deg/s: ``given_deg_s`` for every model, or
    (None) each model's default (:func:`default_velocity_limit_deg_s`); an InputError for a
    model without a datasheet speed, asking for one."""

    def cap(model: str) -> float:
        found = given_deg_s if given_deg_s is not None else default_velocity_limit_deg_s(model)
        if found is None:
            raise InputError(f"no no-load speed is known for {model}: give --max-velocity-deg-s")
        return found

    return cap


class ServoPhysics:
    """State and integration of a chain of servos; angles in radians from each servo's centre."""

    STEP_S = 1e-3
    SETTLED_RAD_S = 1e-3
    SETTLED_PULSES = 0.05

    def __init__(self, models: list[str], rad_per_tick: FloatArray, positions_rad: FloatArray) -> None:
        specs = [motor_for(m) for m in models]
        self.stall = np.array([s.stall_torque_nm for s in specs])
        self.no_load = np.array([s.no_load_speed_rad_s for s in specs])
        self.inertia = np.array([s.inertia_kg_m2 for s in specs])
        self.viscous = np.array([s.viscous_nm_s for s in specs])
        self.coulomb = np.array([s.coulomb_nm for s in specs])
        gains = np.array([s.gains for s in specs], dtype=np.float64)
        self.kpp, self.kpi, self.kpd = gains[:, 0] / 128, gains[:, 1] / 65536, gains[:, 2] / 16
        self.pwm_limit = np.full(len(specs), PWM_FULL)
        self.rad_per_tick = np.asarray(rad_per_tick, dtype=np.float64)
        self.position = np.array(positions_rad, dtype=np.float64)
        self.velocity = np.zeros(len(specs))
        self.goal = self.position.copy()
        self.torque_on = np.zeros(len(specs), dtype=bool)
        self.integral = np.zeros(len(specs))
        self.last_position = self.position.copy()
        self.load = np.zeros(len(specs))
        self.steps = 0  # time is counted in whole controller periods, so it never drifts
        # Operating Mode (e-manual, X series): 3 position, 4 extended position, 1 velocity, 16 PWM;
        # the velocity loop is the X series' PI (KVP = P/128, KVI = I/65536, error in 0.229 rev/min)
        self.mode = np.full(len(specs), POSITION_MODE)
        self.goal_velocity = np.zeros(len(specs))  # rad/s, velocity mode
        self.goal_pwm = np.zeros(len(specs))  # PWM units (885 is 100 %), PWM mode
        self.kvp = np.full(len(specs), 100 / 128)
        self.kvi = np.full(len(specs), 1000 / 65536)
        self.velocity_integral = np.zeros(len(specs))

    @property
    def t_s(self) -> float:
        """Simulated time, seconds: whole controller periods since the start."""
        return self.steps * self.STEP_S

    def step(self) -> None:
        """One 1 ms controller period."""
        dt = self.STEP_S
        error = (self.goal - self.position) / self.rad_per_tick  # pulses
        self.integral = np.where(self.torque_on, self.integral + error, 0.0)
        # D acts on the measured motion, not on the error, so a new goal gives no kick
        rate = -(self.position - self.last_position) / self.rad_per_tick / (dt * 1e3)  # pulses per ms
        self.last_position = self.position.copy()
        pwm = self.kpp * error + self.kpi * self.integral + self.kpd * rate
        speed_error = (self.goal_velocity - self.velocity) / VELOCITY_UNIT
        by_speed = self.torque_on & (self.mode == VELOCITY_MODE)
        self.velocity_integral = np.where(by_speed, self.velocity_integral + speed_error, 0.0)
        pwm = np.where(by_speed, self.kvp * speed_error + self.kvi * self.velocity_integral, pwm)
        pwm = np.where(self.mode == PWM_MODE, self.goal_pwm, pwm)
        duty = np.where(self.torque_on, np.clip(pwm, -self.pwm_limit, self.pwm_limit) / PWM_FULL, 0.0)
        drive = self.stall * (duty - self.velocity / self.no_load)
        # an unpowered motor is shorted through its driver: it brakes, as a real servo does
        drive = np.where(self.torque_on, drive, -self.stall * self.velocity / self.no_load)
        friction = self.viscous * self.velocity + self.coulomb * np.tanh(self.velocity / 0.05)
        self.velocity = self.velocity + dt * (drive - friction) / self.inertia
        self.position = self.position + dt * self.velocity
        self.load = drive / self.stall
        self.steps += 1

    def advance_to(self, t_s: float) -> None:
        """Simulate whole controller periods up to ``t_s``. A chain that has settled (see
        :meth:`settled`) stays as it is, so catching up after a quiet spell costs nothing."""
        target = math.floor(t_s / self.STEP_S + 1e-9)
        while self.steps < target:
            if (target - self.steps) > 1 and self.steps % 8 == 0 and self.settled():
                self.velocity[:] = 0.0
                self.last_position = self.position.copy()
                self.steps = target
                return
            self.step()

    def settled(self) -> bool:
        """Whether nothing will visibly move until a goal changes: every servo slower than
        ``SETTLED_RAD_S`` and, with torque on in a position mode, within ``SETTLED_PULSES`` of its
        goal (what is left to go is then far below one encoder pulse)."""
        if np.any(np.abs(self.velocity) > self.SETTLED_RAD_S):
            return False
        holding = self.torque_on & ((self.mode == POSITION_MODE) | (self.mode == EXTENDED_MODE))
        off_goal = np.abs(self.goal - self.position) / self.rad_per_tick > self.SETTLED_PULSES
        driving = self.torque_on & (
            ((self.mode == VELOCITY_MODE) & (self.goal_velocity != 0.0))
            | ((self.mode == PWM_MODE) & (self.goal_pwm != 0.0))
        )
        return not np.any(holding & off_goal) and not np.any(driving)
