"""Teach mode: the robot limp, posed by hand; each capture a keyframe; a motion file at the end.

:class:`Recording` holds the captured poses and their times and renders the motion file;
:func:`teach` runs the session on an open bus, reading one command per line: an empty line
(Enter) captures the present pose, ``u`` undoes the last capture, ``q`` (or the end of the
input) finishes. ``motionkit record`` is this, with the file written atomically and checked.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from motionkit.bus.base import ServoBus
from motionkit.curve import FloatArray
from motionkit.errors import InputError
from motionkit.profiles.robot import Robot
from motionkit.profiles.writer import MotionText

DEFAULT_SPACING_S = 1.0


@dataclass
class Recording:
    """Poses captured in teach mode. With ``spacing_s`` keyframe k is at ``k * spacing_s``;
    without, at the time of its capture after the first (timed by the presses)."""

    robot: Robot
    spacing_s: float | None = DEFAULT_SPACING_S
    poses_rad: list[FloatArray] = field(default_factory=list)
    captured_s: list[float] = field(default_factory=list)

    def capture(self, positions_rad: FloatArray, at_s: float) -> str | None:
        """Keep a pose; or, when a joint is outside its limits, why not (nothing is kept)."""
        for joint, q in zip(self.robot.joints, positions_rad, strict=True):
            if not joint.min_rad <= q <= joint.max_rad:
                return (
                    f"not captured: joint {joint.name} is at {math.degrees(q):.1f} deg, outside its limits "
                    f"{math.degrees(joint.min_rad):.0f}..{math.degrees(joint.max_rad):.0f}; move it back inside"
                )
        self.poses_rad.append(np.array(positions_rad, dtype=np.float64))
        self.captured_s.append(at_s)
        return None

    def undo(self) -> bool:
        """Drop the last captured pose; whether there was one."""
        if not self.poses_rad:
            return False
        self.poses_rad.pop()
        self.captured_s.pop()
        return True

    @property
    def times_s(self) -> list[float]:
        """Each captured pose's time: evenly spaced with ``spacing_s``, else as captured, from 0."""
        if self.spacing_s is not None:
            return [k * self.spacing_s for k in range(len(self.poses_rad))]
        return [t - self.captured_s[0] for t in self.captured_s]

    def describe(self, index: int) -> str:
        """Keyframe ``index`` in words: its time and each joint's angle in degrees."""
        angles = zip(self.robot.joints, self.poses_rad[index], strict=True)
        pose = ", ".join(f"{j.name} {math.degrees(q):.1f}" for j, q in angles)
        return f"keyframe {index + 1} at {self.times_s[index]:.2f} s: {pose}"

    def motion_text(
        self, name: str, robot_ref: str, method: str = "quintic", period_s: float | None = None
    ) -> MotionText:
        """The motion file; with ``period_s``, a loop that comes back to the first pose then."""
        return MotionText(
            name=name,
            robot=robot_ref,
            joints=self.robot.names,
            method=method,
            loop=period_s is not None,
            period_s=period_s,
            comments=[f"Recorded by hand in teach mode: {len(self.poses_rad)} keyframes."],
            keyframes=[(t, np.degrees(p).tolist(), {}) for t, p in zip(self.times_s, self.poses_rad, strict=True)],
        )

    def save(self, output: Path, method: str = "quintic", loop: bool = False) -> dict[str, Any]:
        """The recording written as the motion file ``output`` (atomically; its robot named
        relative to it), then checked exactly: the check document (``ok``, ``violations``...).
        With ``loop``, the motion comes back to the first pose one spacing after the last."""
        from motionkit.files import output_target, resolve
        from motionkit.profiles import write_motion
        from motionkit.profiles.report import check_document

        if len(self.poses_rad) < 2:
            raise InputError(f"a motion needs 2 keyframes or more, {len(self.poses_rad)} captured: nothing written")
        if loop and self.spacing_s is None:
            raise InputError("a loop needs a spacing: it closes one spacing after the last keyframe")
        period = self.times_s[-1] + self.spacing_s if loop and self.spacing_s is not None else None
        robot_ref = os.path.relpath(resolve(Path(self.robot.path)), output_target(output).parent)
        text = self.motion_text(output.stem, robot_ref, method, period).render()
        return check_document(write_motion(output, text))


HELP = "Enter: capture the pose; u: undo the last; q: finish"


def teach(
    bus: ServoBus,
    recording: Recording,
    commands: IO[str],
    say: Callable[[str], None],
    clock: Callable[[], float] = time.monotonic,
) -> Recording:
    """Capture poses from ``bus`` by the lines of ``commands`` until ``q``, their end or Ctrl-C.
    The caller turns torque off before, and sets it after (:func:`set_torque_at_end`)."""
    say(HELP)
    try:
        for line in iter(commands.readline, ""):
            command = line.strip().lower()
            if command == "":
                refused = recording.capture(bus.read_state().positions_rad, clock())
                say(refused or recording.describe(len(recording.poses_rad) - 1))
            elif command == "u":
                count = len(recording.poses_rad)
                say(f"undone: keyframe {count}" if recording.undo() else "nothing to undo")
            elif command == "q":
                break
            else:
                say(f"unknown command {command!r}; {HELP}")
    except KeyboardInterrupt:  # Ctrl-C finishes, as q does
        say("\ninterrupted: keeping what was captured")
    return recording


# What each --torque-at-end does, in words.
TORQUE_AT_END = {"restore": "torque as it was", "on": "torque on, holding", "off": "torque left off"}


def set_torque_at_end(bus: ServoBus, mode: str, was_on: list[bool]) -> str:
    """After teach mode: ``restore`` each servo's torque as it was, ``on`` for all (holding where
    they are), or ``off`` (as teach mode left them). Returns what was done, in words."""
    if mode == "on":
        bus.torque(True)
    elif mode == "restore" and any(was_on):
        bus.torque(True, [i for i, on in enumerate(was_on) if on])
    return TORQUE_AT_END[mode]


__all__ = ["DEFAULT_SPACING_S", "TORQUE_AT_END", "Recording", "set_torque_at_end", "teach"]
