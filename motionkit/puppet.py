"""Leader-follower puppeteering: a limp leader chain, posed by hand, drives a follower robot live.

The leader is read at a steady rate (its torque off, so a hand can move it); each reading,
joint by joint (by name: the leader and the follower may be different robots sharing joint
names), becomes the follower's target through :meth:`LiveRobot.set_target`, which plans a
time-optimal move there within the follower's limits from its commanded state. So however
fast the hand moves, the follower keeps every limit: it lags instead. A leader pose beyond a
follower joint's range is held at the edge, and the report says how far past it the hand went.
``motionkit puppet`` is this, with a live follower and the leader on a serial port (or an
emulated chain moved with ``hand ID DEG``); ``--record`` saves the follower's session as a
motion file (:meth:`LiveRobot.record`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from motionkit.bus.base import ServoBus
from motionkit.curve import FloatArray
from motionkit.errors import BusError, InputError, MotionkitError
from motionkit.live import LiveRobot
from motionkit.numbers import real
from motionkit.profiles.robot import Robot


@dataclass
class PuppetReport:
    """How a session ended (``completed``: its duration ran out; ``stopped``: asked to stop;
    ``fault``: the leader's bus failed, or the follower's fault), why, how many leader readings
    drove the follower, how far past each follower joint's range the leader went (rad, for the
    joints it did), and the follower's worst lag behind the leader (rad, commanded)."""

    outcome: str
    message: str
    readings: int = 0
    beyond_rad: dict[str, float] = field(default_factory=dict)
    worst_lag_rad: float = 0.0

    @property
    def ok(self) -> bool:
        return self.outcome in ("completed", "stopped")


def shared_joints(leader: Robot, follower: Robot) -> tuple[list[int], list[str]]:
    """The leader's joints that the follower has too (by name): their indices on the leader and
    their names. InputError where there are none."""
    names = [n for n in leader.names if n in follower.names]
    if not names:
        raise InputError(
            f"the leader ({', '.join(leader.names)}) and the follower ({', '.join(follower.names)}) "
            "share no joint name: nothing to follow"
        )
    return [leader.names.index(n) for n in names], names


def puppeteer(
    leader: ServoBus,
    leader_robot: Robot,
    follower: LiveRobot,
    *,
    rate_hz: float = 50.0,
    duration_s: float | None = None,
    stop: Callable[[], bool] = lambda: False,
    progress: Callable[[float, FloatArray, FloatArray], None] | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> PuppetReport:
    """Drive ``follower`` from ``leader`` (an open bus, its torque turned off here and left off)
    at ``rate_hz`` until ``duration_s`` runs out or ``stop()`` says so; then the follower stops
    smoothly where it is and holds. ``progress(t, leader_rad, follower_rad)`` hears each reading
    (the shared joints, in the leader's order). Radians and seconds."""
    rate = real(rate_hz, "rate_hz")
    if not (math.isfinite(rate) and 1.0 <= rate <= 1000.0):
        raise InputError(f"rate_hz must be within 1..1000, got {rate_hz!r}")
    if duration_s is not None:
        duration_s = real(duration_s, "duration_s")
        if not (math.isfinite(duration_s) and duration_s > 0):
            raise InputError(f"duration_s must be a number of seconds > 0, got {duration_s!r}")
    columns, names = shared_joints(leader_robot, follower.robot)
    limits = follower.limits.select(names)
    follower_columns = [follower.names.index(n) for n in names]
    report = PuppetReport("completed", "the session ran its time")
    leader.torque(False)  # a hand poses it
    period = 1.0 / rate
    start = clock()
    deadline = start
    try:
        while True:
            now = clock()
            if duration_s is not None and now - start >= duration_s:
                break
            if stop():
                report.outcome, report.message = "stopped", "stopped"
                break
            try:
                reading = leader.read_state().positions_rad[columns]
            except BusError as err:
                report.outcome, report.message = "fault", f"the leader's bus: {err}"
                break
            held = np.clip(reading, limits.min_rad, limits.max_rad)
            for name, asked, kept in zip(names, reading, held, strict=True):
                if asked != kept:
                    report.beyond_rad[name] = max(report.beyond_rad.get(name, 0.0), abs(float(asked - kept)))
            follower.set_target(dict(zip(names, held.tolist(), strict=True)))
            report.readings += 1
            commanded = follower.state().positions_rad[follower_columns]
            report.worst_lag_rad = max(report.worst_lag_rad, float(np.abs(held - commanded).max()))
            if progress is not None:
                progress(now - start, held, commanded)
            deadline = max(deadline + period, clock())  # a late reading is not made up for
            time.sleep(max(0.0, deadline - clock()))
    except MotionkitError as err:  # the follower's fault (raised from its next call)
        report.outcome, report.message = "fault", str(err)
        return report
    except KeyboardInterrupt:
        report.outcome, report.message = "stopped", "interrupted"
    follower.stop()
    return report


__all__ = ["PuppetReport", "puppeteer", "shared_joints"]
