"""SimBus: the servo model in-process, on the bus interface, in fast-forward time.

A real bus that ships in the package: scripts and CI can play against it with no hardware. Time
advances only when asked (``advance``), or follows an injected clock, so a minute of motion
simulates as fast as the CPU allows.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from motionkit.bus.base import BusState, ServoInfo
from motionkit.bus.dynamixel.protocol import X_FIRMWARE
from motionkit.bus.physics import ServoPhysics
from motionkit.curve import FloatArray
from motionkit.errors import BusError
from motionkit.profiles.robot import Robot


class SimBus:
    """The servo model behind :class:`~motionkit.bus.base.ServoBus`.

    ``start_rad`` is where the joints rest at the start (default: each joint's zero, or the
    middle of its range when zero is outside it). With ``clock`` (a callable returning seconds),
    every call first simulates up to the clock's time; otherwise call :meth:`advance`.
    """

    def __init__(
        self, robot: Robot, start_rad: ArrayLike | None = None, clock: Callable[[], float] | None = None
    ) -> None:
        self.robot = robot
        joints = robot.joints
        start = robot.neutral_rad if start_rad is None else np.asarray(start_rad, dtype=np.float64)
        servo = robot.codec.servo_rad(start)
        self.physics = ServoPhysics([j.model.name for j in joints], robot.codec.rad_per_tick, servo)
        self.clock = clock
        self.epoch = clock() if clock is not None else 0.0  # simulated time starts at 0
        self.errors = np.zeros(len(joints), dtype=np.int64)
        self.is_open = False
        self.goals_sent = 0

    # ------------------------------------------------------------------ the ServoBus side
    def __enter__(self) -> SimBus:
        self.is_open = True
        return self

    def __exit__(self, *exc: object) -> None:
        self.is_open = False

    def ping(self) -> tuple[ServoInfo, ...]:
        """What each simulated servo says of itself: id, model and firmware, in robot order."""
        self._ready()
        return tuple(ServoInfo(j.id, j.model.name, j.model.model_number or 0, X_FIRMWARE) for j in self.robot.joints)

    def torque(self, enabled: bool, joints: Sequence[int] | None = None) -> None:
        """Torque on or off for all joints (or the indices ``joints``); on holds where each servo is."""
        self._ready()
        which = slice(None) if joints is None else list(joints)
        self.physics.torque_on[which] = enabled
        if enabled:  # hold where the servo is, as a real one does when torque comes on
            self.physics.goal[which] = self.physics.position[which]

    def write_goals(self, positions_rad: FloatArray) -> None:
        """Goal positions of every joint, radians in robot order, quantised to ticks as on the wire; BusError for a
        goal outside a joint's limits."""
        self._ready()
        goals = np.asarray(positions_rad, dtype=np.float64)
        if goals.shape != (len(self.robot.joints),) or not np.all(np.isfinite(goals)):
            raise BusError(f"write_goals needs {len(self.robot.joints)} finite positions, got {goals.shape}")
        for joint, goal in zip(self.robot.joints, goals, strict=True):
            if not joint.min_rad - 1e-9 <= goal <= joint.max_rad + 1e-9:
                raise BusError(f"joint {joint.name}: goal {np.degrees(goal):.2f} deg is outside its limits; not sent")
        # quantised, as on the wire; a servo in shutdown (hardware error) ignores its goal
        codec = self.robot.codec
        goal = codec.servo_rad_of_ticks(codec.ticks(goals))
        self.physics.goal = np.where(self.errors != 0, self.physics.goal, goal)
        self.goals_sent += 1

    def read_state(self) -> BusState:
        """Where every joint is (to the encoder's resolution) and how fast it moves."""
        self._ready()
        physics = self.physics
        codec = self.robot.codec
        positions = codec.from_ticks(np.rint(codec.servo_ticks(physics.position)))  # the encoder's resolution
        velocities = codec.direction * physics.velocity
        return BusState(physics.t_s, positions, velocities, tuple(int(e) for e in self.errors))

    # ------------------------------------------------------------------- simulation side
    def advance(self, seconds: float) -> None:
        """Simulate ``seconds`` more (fast-forward: as fast as the CPU allows)."""
        self.physics.advance_to(self.physics.t_s + seconds)

    def raise_hardware_error(self, joint: str, bits: int) -> None:
        """Make a servo report a hardware error (and drop its torque, as the real one does)."""
        index = self.robot.names.index(joint)
        self.errors[index] = bits
        self.physics.torque_on[index] = False

    def _ready(self) -> None:
        if not self.is_open:
            raise BusError("the bus is not open: use it in a `with` block")
        if self.clock is not None:
            self.physics.advance_to(self.clock() - self.epoch)
