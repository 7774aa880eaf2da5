"""Fewer keyframes: the least of a dense recording's samples that a family needs to pass within
a tolerance of every sample.

Greedy refinement: the first and last samples (a loop: three spread over its period), then in
each round, for every stretch between kept samples where the fitted curve strays more than the
tolerance from a sample, that stretch's worst sample is kept too. An interpolating family
passes through what it keeps, so this ends, at the latest with every sample kept; each round
is one fit and one evaluation at every sample.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionkit.curve import FloatArray
from motionkit.errors import InputError


def reduce_keyframes(
    times_s: ArrayLike,
    poses_rad: ArrayLike,
    tolerance_rad: float,
    method: str = "natural",
    periodic: bool = False,
    period_s: float | None = None,
    per_sample: Mapping[str, ArrayLike] | None = None,
) -> NDArray[np.intp]:
    """Indices of the samples to keep, in order, so that ``method`` through them passes within
    ``tolerance_rad`` of every sample (all joints). ``periodic``: the samples are one period of
    a loop of ``period_s`` (the closing sample not repeated). ``per_sample``: options of the
    method given for every sample (e.g. ``velocities_rad_s``), each kept sample's passed on."""
    from motionkit.families import INTERPOLATING, interpolate

    if method not in INTERPOLATING:
        raise InputError(f"{method} does not pass through its keyframes: reduce with an interpolating method")
    times = np.asarray(times_s, dtype=np.float64)
    poses: FloatArray = np.asarray(poses_rad, dtype=np.float64)
    if poses.ndim == 1:
        poses = poses[:, None]
    tolerance = float(tolerance_rad)
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"tolerance_rad must be finite and > 0, got {tolerance_rad!r}")
    arrays = {key: np.asarray(values, dtype=np.float64) for key, values in (per_sample or {}).items()}
    n = times.size
    least = 3 if periodic else 2
    if n <= least:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[np.linspace(0, n - 1, least).round().astype(int) if not periodic else [0, n // 3, (2 * n) // 3]] = True
    while True:
        kept = np.flatnonzero(keep)
        options = {key: values[kept] for key, values in arrays.items()}
        curve = interpolate(times[kept], poses[kept], method, periodic=periodic, period_s=period_s, **options)
        error = np.abs(curve(times) - poses).max(axis=1)
        if error.max() <= tolerance:
            return kept
        # each stretch from one kept sample to the next: its worst sample, where beyond the tolerance
        stretch = np.cumsum(keep) - 1  # the kept sample each sample follows
        worst = np.full(kept.size, -1)
        best = np.full(kept.size, tolerance)
        for i in np.flatnonzero(error > tolerance):  # the stretches' worst, over the samples out
            if error[i] > best[stretch[i]]:
                best[stretch[i]], worst[stretch[i]] = error[i], i
        keep[worst[worst >= 0]] = True


__all__ = ["reduce_keyframes"]
