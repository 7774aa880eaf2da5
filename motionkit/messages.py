"""What a script and its live robot's loop process say to each other, and the state they share.

The script (:mod:`motionkit.live`) sends commands down a pipe; the loop process
(:mod:`motionkit.live_server`) answers on the same pipe: ready (or why not), each move's report
when it ends, a fault as it happens, the player's report once closed. Every message is one of
the dataclasses below. The commanded and measured state goes the other way through shared
memory, written every cycle under a sequence count (odd while being written): its layout is
:class:`SharedLayout`, the one place that says where each value lies.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np

from motionkit.curve import FloatArray, JointCurve
from motionkit.errors import MotionkitError
from motionkit.profiles.robot import Robot


class Outcome(StrEnum):
    """How a move ended (a string: ``report.outcome == "completed"`` reads as it should)."""

    COMPLETED = "completed"
    REPLACED = "replaced"  # a newer move took over
    CANCELLED = "cancelled"  # cancel(), stop(), or the robot closed
    REFUSED = "refused"  # no move reaches the target within the limits from where it would start
    FAULT = "fault"


@dataclass(frozen=True)
class MoveReport:
    """How a move ended. ``outcome``: see :class:`Outcome` (``wait`` raises LimitError for a
    refused move and the fault for a faulted one). ``duration_s``: what ran, from when the move
    began to move to when it ended (or was replaced). ``note``: what the move generator had to
    change (a timed move stretched to keep the limits), or empty."""

    outcome: Outcome
    message: str
    duration_s: float
    note: str = ""

    @property
    def ok(self) -> bool:
        """Whether the move completed."""
        return self.outcome == Outcome.COMPLETED


# ------------------------------------------------------------------ script -> loop
@dataclass(frozen=True)
class Start:
    """The first message: the robot to play (the script's own object) and how."""

    robot: Robot
    port: str | None
    rate_hz: float
    read_every: int | None
    log: str | None
    log_header: list[str] | None
    emulator_args: list[str]
    realtime: bool = True  # ask the OS for real-time scheduling (motionkit.scheduler.ask_realtime)


@dataclass(frozen=True)
class Goto:
    """A move to ``target_rad`` (joints,), NaN where the joint holds its present target."""

    move_id: int
    target_rad: FloatArray
    duration_s: float | None
    ease: str
    queue: bool
    strict: bool = False  # refused rather than stretched where the limits need more time
    amount: float | None = None  # the cartoon ease's anticipation and overshoot (None: its own)


@dataclass(frozen=True)
class Play:
    """A motion of the joints it names, blended in; ``loops`` None: forever."""

    move_id: int
    motion: JointCurve
    loops: int | None
    queue: bool
    start_mono_s: float | None = None  # when (time.monotonic) the motion begins: reached ahead, then waited for


@dataclass(frozen=True)
class Target:
    """A new target as fast as the limits allow (NaN: the joint holds), owned by nobody."""

    target_rad: FloatArray


@dataclass(frozen=True)
class Pause:
    """The motion playing comes to rest where it is, and waits there to be resumed."""

    move_id: int


@dataclass(frozen=True)
class Resume:
    """The paused motion goes on from where it paused, reached with a move."""

    move_id: int


@dataclass(frozen=True)
class Seek:
    """The motion playing (or paused) taken to ``t_s`` into it with a move, never a jump."""

    move_id: int
    t_s: float


@dataclass(frozen=True)
class Cancel:
    """Stop this move smoothly (a queued one is dropped)."""

    move_id: int


@dataclass(frozen=True)
class Stop:
    """Stop everything smoothly to rest; ``move_id`` is the stop's own report."""

    move_id: int


@dataclass(frozen=True)
class LayerStart:
    """A layer added on top of whatever the robot does: ``motion``'s columns (joints by name)
    times a weight that fades in from 0 to ``weight`` over ``fade_in_s``."""

    layer_id: int
    motion: JointCurve
    weight: float
    fade_in_s: float


@dataclass(frozen=True)
class LayerChange:
    """A running layer's weight eased to ``weight`` over ``over_s`` (None: as fast as the limits
    allow); ``end``: to 0, and the layer is over. ``change_id`` is the change's own report: it
    ends as the change gets under way, or is refused."""

    layer_id: int
    change_id: int
    weight: float
    over_s: float | None
    end: bool


@dataclass(frozen=True)
class Close:
    """Stop smoothly, hold (or torque off), close the bus, end the process."""

    torque_off: bool


Command = Goto | Play | Target | Cancel | Stop | Close | LayerStart | LayerChange | Pause | Resume | Seek


# ------------------------------------------------------------------ loop -> script
@dataclass(frozen=True)
class Ready:
    """The bus is open and the loop runs: where, what opening it noted, how often it reads."""

    port: str
    notes: list[str]
    read_every: int
    scheduling: str = ""  # how the OS schedules the loop (motionkit.scheduler.Scheduling)


@dataclass(frozen=True)
class Failed:
    """The loop could not start, as the error it was."""

    error: MotionkitError


@dataclass(frozen=True)
class Ended:
    """A move's report."""

    move_id: int
    report: MoveReport


@dataclass(frozen=True)
class Fault:
    """The robot faulted (it stops smoothly), as the error it was."""

    error: MotionkitError


@dataclass(frozen=True)
class Closed:
    """The loop has ended: the player's report (PlayReport)."""

    report: Any


Reply = Ready | Failed | Ended | Fault | Closed


# ------------------------------------------------------------------ the shared state
@dataclass(frozen=True)
class SharedState:
    """One cycle's published state. ``t_s``: loop time of the last goal sent (seconds since
    the loop started); arrays (joints,); ``published_s``: the loop's monotonic clock when it
    wrote this (the script's liveness check); ``rate_hz``: the rate the loop achieved lately."""

    t_s: float
    positions_rad: FloatArray
    velocities_rad_s: FloatArray
    accelerations_rad_s2: FloatArray
    measured_positions_rad: FloatArray
    measured_t_s: float
    motion_s: float
    worst_tracking_rad: float
    cycles: int
    missed: int
    rate_hz: float
    published_s: float
    gaps: int = 0  # gaps in the goals so far (the robot taken at rest where it stood)


class SharedLayout:
    """Where each value of :class:`SharedState` lies in the shared float64 array: a sequence
    count first (odd while the loop writes), then the state's fields in their order."""

    _SCALARS_BEFORE = ("t_s",)
    _ARRAYS = ("positions_rad", "velocities_rad_s", "accelerations_rad_s2", "measured_positions_rad")
    _SCALARS_AFTER = (
        "measured_t_s",
        "motion_s",
        "worst_tracking_rad",
        "cycles",
        "missed",
        "rate_hz",
        "published_s",
        "gaps",
    )

    def __init__(self, joints: int) -> None:
        self.joints = joints
        self.size = 1 + len(self._SCALARS_BEFORE) + len(self._ARRAYS) * joints + len(self._SCALARS_AFTER)

    def write(self, shared: FloatArray, state: SharedState) -> None:
        """Publish ``state`` (the loop's side)."""
        values = np.concatenate(
            [
                [state.t_s],
                *(getattr(state, name) for name in self._ARRAYS),
                [getattr(state, name) for name in self._SCALARS_AFTER],
            ]
        )
        shared[0] += 1  # odd: being written
        shared[1 : 1 + values.size] = values
        shared[0] += 1

    def read(self, shared: FloatArray, patience_s: float = math.inf) -> SharedState | None:
        """The last state published (the script's side): a consistent copy, never half written;
        None where the loop has been in the middle of writing it for ``patience_s`` (a write
        takes microseconds: a loop stopped there, or dead, is the caller's to tell apart)."""
        until = time.monotonic() + patience_s
        while True:
            seq = float(shared[0])
            values = shared[1 : self.size].copy()
            if seq == float(shared[0]) and int(seq) % 2 == 0:
                break
            if time.monotonic() > until:
                return None
            time.sleep(0)
        n = self.joints
        arrays = [values[1 + k * n : 1 + (k + 1) * n] for k in range(len(self._ARRAYS))]
        rest = values[1 + len(self._ARRAYS) * n :]
        scalars = dict(zip(self._SCALARS_AFTER, (float(v) for v in rest), strict=True))
        p, v, a, m = arrays
        return SharedState(
            float(values[0]),
            p,
            v,
            a,
            m,
            scalars["measured_t_s"],
            scalars["motion_s"],
            scalars["worst_tracking_rad"],
            int(scalars["cycles"]),
            int(scalars["missed"]),
            scalars["rate_hz"],
            scalars["published_s"],
            int(scalars["gaps"]),
        )

    def published(self, shared: FloatArray) -> bool:
        """Whether the loop has published anything yet."""
        return float(shared[0]) > 0 and not math.isnan(float(shared[0]))


__all__ = [
    "Cancel",
    "Close",
    "Closed",
    "Command",
    "Ended",
    "Failed",
    "Fault",
    "Goto",
    "LayerChange",
    "LayerStart",
    "MoveReport",
    "Outcome",
    "Pause",
    "Play",
    "Ready",
    "Reply",
    "Resume",
    "Seek",
    "SharedLayout",
    "SharedState",
    "Start",
    "Stop",
    "Target",
]
