"""Sampled curves to CSV or NPZ, in degrees: ``t_s`` then ``<joint>_deg`` per joint."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from motionkit.stream import Samples


def columns(joints: Sequence[str], derivatives: bool) -> list[str]:
    """Column names of an export: ``t_s``, then degrees (and deg/s, deg/s² with ``derivatives``) per joint."""
    names = ["t_s", *(f"{j}_deg" for j in joints)]
    if derivatives:
        names += [f"{j}_deg_s" for j in joints] + [f"{j}_deg_s2" for j in joints]
    return names


def table(samples: Samples, derivatives: bool) -> np.ndarray:
    """The samples as one array, in degrees, one column per name of :func:`columns`."""
    parts = [samples.t_s[:, None], np.degrees(samples.positions_rad)]
    if derivatives:
        parts += [np.degrees(samples.velocities_rad_s), np.degrees(samples.accelerations_rad_s2)]
    return np.hstack(parts)


def to_csv(samples: Samples, joints: Sequence[str], derivatives: bool) -> str:
    """The samples as CSV text, with a header row."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns(joints, derivatives))
    for row in table(samples, derivatives):
        writer.writerow([f"{row[0]:.9g}", *(f"{v:.9g}" for v in row[1:])])
    return out.getvalue()


def write(samples: Samples, joints: Sequence[str], path: Path, derivatives: bool) -> None:
    """CSV or NPZ by the file's suffix (NPZ holds one array per column, named as in the CSV)."""
    if path.suffix.lower() == ".npz":
        data = table(samples, derivatives)
        arrays: dict[str, Any] = {name: data[:, k] for k, name in enumerate(columns(joints, derivatives))}
        np.savez(path, **arrays)
    else:
        path.write_text(to_csv(samples, joints, derivatives), encoding="utf-8")
