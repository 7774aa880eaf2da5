"""Validated keyframes, closed for loops, and the neighbourhood quantities families share."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from motionkit.curve import FloatArray
from motionkit.errors import KeyframeError
from motionkit.numbers import float_array, real

# A loop given without period_s must repeat its first pose; this much difference is rounding.
_SEAM_TOLERANCE_RAD = 1e-12
# Keyframes closer than this (a thousandth of a servo's 1 ms control period) would make a
# segment's coefficients overflow, h**-5 for a quintic; times and poses beyond these sizes too.
MIN_SPACING_S = 1e-6
MAX_TIME_S = 1e9
MAX_POSE_RAD = 1e6


@dataclass(frozen=True, eq=False)
class Keyframes:
    """Strictly increasing times and poses; a loop carries its closing keyframe.

    For a periodic motion the last row repeats the first pose at ``times_s[0] + period``, so a
    loop of ``n`` distinct poses has ``n + 1`` rows and ``n`` segments.
    """

    times_s: FloatArray  # (n,)
    poses_rad: FloatArray  # (n, joints)
    periodic: bool

    @property
    def count(self) -> int:
        """Number of keyframes."""
        return int(self.times_s.size)

    @property
    def segments(self) -> int:
        """Number of segments between keyframes (one more for a loop, which closes)."""
        return self.count - 1

    @property
    def joints(self) -> int:
        """Number of joints."""
        return int(self.poses_rad.shape[1])

    @property
    def distinct(self) -> int:
        """Number of distinct poses: a loop's closing keyframe is not counted."""
        return self.count - 1 if self.periodic else self.count

    @cached_property
    def durations_s(self) -> FloatArray:
        """Segment lengths ``h``, shape (segments,)."""
        return np.diff(self.times_s)

    @cached_property
    def chord_velocities(self) -> FloatArray:
        """Mean velocity of each segment ``delta = (p[i+1] - p[i]) / h``, shape (segments, joints)."""
        return np.diff(self.poses_rad, axis=0) / self.durations_s[:, None]

    def around(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Neighbouring segments of every keyframe: ``(h_left, h_right, delta_left, delta_right)``.

        Shapes (n,) and (n, joints). A loop wraps round the seam; an open curve has no left
        segment at its first keyframe and no right one at its last: those entries are NaN and
        each family fills them from its own end condition.
        """
        h, delta = self.durations_s, self.chord_velocities
        if self.periodic:
            left = np.r_[self.segments - 1, np.arange(self.segments)]
            right = np.r_[np.arange(self.segments), 0]
            return h[left], h[right], delta[left], delta[right]
        nan_h, nan_d = np.full(1, np.nan), np.full((1, self.joints), np.nan)
        return (
            np.concatenate([nan_h, h]),
            np.concatenate([h, nan_h]),
            np.concatenate([nan_d, delta]),
            np.concatenate([delta, nan_d]),
        )

    def per_keyframe(self, values: ArrayLike, name: str) -> FloatArray:
        """Broadcast an option given per distinct keyframe (or once) to every row, shape (n, joints).

        Accepts a scalar, one value per joint ``(joints,)``, one per keyframe ``(keyframes,)``
        or the full ``(keyframes, joints)``; a loop's closing row repeats the first.
        """
        array = float_array(values, name, KeyframeError)
        shape = (self.distinct, self.joints)
        if array.ndim == 1 and array.size == self.distinct:
            if array.size == self.joints and array.size > 1:
                raise KeyframeError(
                    f"{name} of length {array.size} is ambiguous ({array.size} keyframes and "
                    f"{array.size} joints); pass shape (keyframes, 1) or (1, joints)"
                )
            array = array[:, None]
        try:
            full = np.broadcast_to(array, shape)
        except ValueError:
            raise KeyframeError(
                f"{name} has shape {array.shape}; expected a scalar, ({self.joints},) per joint, "
                f"({self.distinct},) per keyframe or {shape}"
            ) from None
        if not np.all(np.isfinite(full)):
            raise KeyframeError(f"{name} must be finite")
        if self.periodic:
            full = np.concatenate([full, full[:1]])
        return np.array(full)


def make_keyframes(
    times_s: ArrayLike, poses_rad: ArrayLike, periodic: bool = False, period_s: float | None = None
) -> Keyframes:
    """Validate keyframes once, at the edge, with messages that name the keyframe and joint.

    ``poses_rad`` has shape (keyframes, joints); a 1-D array is one joint. For a loop,
    ``period_s`` is the time from the first keyframe until its pose comes round again; without
    it the last keyframe must repeat the first pose and closes the loop itself.
    """
    times = float_array(times_s, "times_s", KeyframeError)
    poses = float_array(poses_rad, "poses_rad", KeyframeError)
    if times.ndim != 1:
        raise KeyframeError(f"times_s must be 1-D, got shape {times.shape}")
    if poses.ndim == 1:
        poses = poses[:, None]
    if poses.ndim != 2 or poses.shape[0] != times.size:
        raise KeyframeError(
            f"poses_rad must have shape (keyframes, joints) = ({times.size}, joints), got {poses.shape}"
        )
    if poses.shape[1] == 0:
        raise KeyframeError("poses_rad has no joints")
    if times.size < 2:
        raise KeyframeError(f"at least 2 keyframes are needed, got {times.size}")
    for k in range(times.size):
        if not math.isfinite(times[k]):
            raise KeyframeError(f"t_s of keyframe {k} is {float(times[k])!r}; times must be finite")
    bad = np.argwhere(~np.isfinite(poses))
    if bad.size:
        k, j = (int(v) for v in bad[0])
        raise KeyframeError(f"pose of keyframe {k}, joint {j} is {float(poses[k, j])!r}; poses must be finite")
    for k in range(1, times.size):
        if not times[k] > times[k - 1]:
            raise KeyframeError(f"t_s of keyframe {k} ({times[k]:g}) is not after keyframe {k - 1} ({times[k - 1]:g})")
        if times[k] - times[k - 1] < MIN_SPACING_S:
            raise KeyframeError(
                f"keyframe {k} is {times[k] - times[k - 1]:.3g} s after keyframe {k - 1}; "
                f"keyframes are at least {MIN_SPACING_S:g} s apart"
            )
    if np.abs(times).max() > MAX_TIME_S or np.abs(poses).max() > MAX_POSE_RAD:
        raise KeyframeError(f"times are at most {MAX_TIME_S:g} s and poses {MAX_POSE_RAD:g} rad in size")
    if not periodic:
        if period_s is not None:
            raise KeyframeError("period_s is only meaningful with periodic=True")
        return Keyframes(times, poses, periodic=False)
    if period_s is None:
        gap = np.abs(poses[-1] - poses[0])
        if np.any(gap > _SEAM_TOLERANCE_RAD):
            j = int(np.argmax(gap))
            raise KeyframeError(
                "periodic=True without period_s needs the last keyframe to repeat the first pose; "
                f"joint {j} differs by {gap[j]:.3g} rad (or give period_s)"
            )
        poses = poses.copy()
        poses[-1] = poses[0]
        return Keyframes(times, poses, periodic=True)
    period = real(period_s, "period_s", KeyframeError)
    span = float(times[-1] - times[0])
    if not (math.isfinite(period) and period - span >= MIN_SPACING_S):
        raise KeyframeError(
            f"period_s ({period:g}) must be longer than the time from the first to the last keyframe ({span:g} s), "
            f"by {MIN_SPACING_S:g} s at least"
        )
    if abs(times[0] + period) > MAX_TIME_S:
        raise KeyframeError(f"period_s ({period:g}) ends the loop beyond {MAX_TIME_S:g} s")
    return Keyframes(np.r_[times, times[0] + period], np.vstack([poses, poses[:1]]), periodic=True)
