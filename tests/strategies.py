"""Hypothesis strategies: random keyframes, poses and live robots' commands."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from hypothesis import strategies as st

from motionkit import compose
from motionkit.eases import EASES
from motionkit.messages import Cancel, Goto, LayerChange, LayerStart, Pause, Play, Resume, Seek, Target


@dataclass(frozen=True)
class Case:
    """Random keyframes as a user would pass them to ``interpolate``."""

    times_s: np.ndarray
    poses_rad: np.ndarray
    periodic: bool
    period_s: float | None

    @property
    def kwargs(self) -> dict[str, object]:
        return {"periodic": self.periodic, "period_s": self.period_s}

    def closed(self) -> tuple[np.ndarray, np.ndarray]:
        """Times and poses with a loop's closing keyframe appended (for oracles)."""
        if not self.periodic:
            return self.times_s, self.poses_rad
        assert self.period_s is not None
        return (
            np.r_[self.times_s, self.times_s[0] + self.period_s],
            np.vstack([self.poses_rad, self.poses_rad[:1]]),
        )


@st.composite
def cases(
    draw: st.DrawFn,
    min_knots: int = 2,
    max_knots: int = 60,
    max_joints: int = 24,
    periodic: bool | None = None,
    spread: float = 20.0,
) -> Case:
    """2-60 keyframes, 1-24 joints, segment lengths differing up to ``spread`` times."""
    loop = draw(st.booleans()) if periodic is None else periodic
    n = draw(st.integers(max(min_knots, 2), max_knots))
    joints = draw(st.integers(1, max_joints))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    ratio = draw(st.floats(1.0, spread))
    base = draw(st.sampled_from([0.01, 0.1, 0.5, 2.0]))
    durations = base * np.exp(rng.uniform(0.0, np.log(ratio), n))  # n-1 segments, + 1 for the seam
    start = draw(st.sampled_from([0.0, -1.5, 3.25]))
    times = start + np.concatenate([[0.0], np.cumsum(durations[: n - 1])])
    poses = rng.uniform(-1.5, 1.5, (n, joints))
    period = float(times[-1] - times[0] + durations[-1]) if loop else None
    return Case(times, poses, loop, period)


@st.composite
def poses(draw: st.DrawFn, limits: Any) -> np.ndarray:
    """A pose a live robot's script asks of a robot with ``limits`` (JointLimits): each joint
    inside its range, on either end, or NaN (it keeps its target)."""
    n = limits.joints
    u = np.array(draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n)))
    kind = np.array(draw(st.lists(st.integers(0, 5), min_size=n, max_size=n)))
    pose = limits.min_rad + (limits.max_rad - limits.min_rad) * u
    pose = np.select([kind == 1, kind == 2], [limits.max_rad, limits.min_rad], pose)
    return np.where(kind >= 4, np.nan, pose)


@st.composite
def live_commands(draw: st.DrawFn, robot: Any, motion: Any, ids: list[int]) -> object:
    """One public command of the live robot (of a Robot playing ``motion``, a Motion, when asked
    to play), as its planner gets it; ``ids``: the move ids so far (a new one is appended)."""
    limits = robot.limits()
    new = len(ids) + 1
    kind = draw(
        st.sampled_from(["goto", "timed", "target", "play", "cancel", "pause", "resume", "seek", "layer", "fade"])
    )
    if kind in ("goto", "timed"):
        ids.append(new)
        duration = draw(st.sampled_from([0.05, 0.3, 1.0, 2.5])) if kind == "timed" else None
        strict = duration is not None and draw(st.integers(0, 4)) == 0
        return Goto(new, draw(poses(limits)), duration, draw(st.sampled_from(EASES)), draw(st.booleans()), strict)
    if kind == "target":
        return Target(draw(poses(limits)))
    if kind == "play":
        ids.append(new)
        loops = draw(st.sampled_from([1, 2, None]))
        return Play(new, motion.named(), loops, draw(st.booleans()))
    if kind == "layer":
        ids.append(new)
        joint = draw(st.sampled_from(limits.names or ()))
        wave = compose.oscillator([joint], math.radians(draw(st.sampled_from([2.0, 6.0]))), period_s=1.5)
        return LayerStart(new, wave, draw(st.sampled_from([0.5, 1.0])), draw(st.sampled_from([0.05, 0.3])))
    target = draw(st.sampled_from(ids)) if ids else 1
    if kind == "fade":
        ids.append(new)
        return LayerChange(target, new, 0.0, draw(st.sampled_from([None, 0.2])), draw(st.booleans()))
    ids.append(new)
    if kind == "cancel":
        return Cancel(target)
    if kind == "pause":
        return Pause(new)
    if kind == "resume":
        return Resume(new)
    return Seek(new, draw(st.sampled_from([0.0, 0.4, 1.1, 3.0])))
