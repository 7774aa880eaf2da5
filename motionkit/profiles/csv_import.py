"""``motionkit import csv``: a time column and one column per joint, degrees, into a motion file.

The format is the one ``motionkit export`` writes: ``t_s``, then ``<joint>_deg`` (or just
``<joint>``) per joint; the velocity and acceleration columns ``export --derivatives`` adds
(``<joint>_deg_s``, ``<joint>_deg_s2``) are read past, as the curve fitted through the positions
has its own. Every error names the CSV's line.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionkit.errors import ProfileError
from motionkit.families.keyframes import MIN_SPACING_S
from motionkit.files import read_text, resolve
from motionkit.profiles.robot import Robot
from motionkit.profiles.schema import RANGES, suggest
from motionkit.profiles.writer import MotionText

_DERIVATIVES = ("_deg_s2", "_deg_s")  # the longer suffix first: "_deg_s" ends "_deg_s2"'s stem


@dataclass(frozen=True)
class Columns:
    """What a CSV holds: the joints of its position columns, and per keyframe its time, its
    pose (degrees) and the line of the file it was on."""

    joints: list[str]
    times_s: list[float]
    poses_deg: list[list[float]]
    lines: list[int]


def _rows(path: Path) -> Iterator[tuple[int, list[str]]]:
    """(line number, cells) of each row that is not blank."""
    text = read_text(path, "CSV file")
    reader = csv.reader(text.splitlines())
    while True:
        try:
            row = next(reader)
        except StopIteration:
            return
        except csv.Error as err:
            raise ProfileError(str(path), f"line {reader.line_num}: {err}") from None
        if any(cell.strip() for cell in row):
            yield reader.line_num, row


def _header(file: str, header: list[str], robot: Robot) -> tuple[list[str], list[int]]:
    """The joints of the position columns, and the indices of those columns."""
    if header[0] != "t_s":
        raise ProfileError(file, f"line 1: the first column must be t_s, not {header[0][:40]!r}")
    names = set(header)
    joints: list[str] = []
    kept: list[int] = []
    for index, cell in enumerate(header[1:], start=1):
        stem = next((cell.removesuffix(s) for s in _DERIVATIVES if cell.endswith(s)), None)
        if stem is not None and stem in robot.names and (f"{stem}_deg" in names or stem in names):
            continue  # export --derivatives: the fitted curve has its own
        name = cell.removesuffix("_deg")
        if name not in robot.names:
            raise ProfileError(
                file, f"line 1: column {cell[:40]!r} is not a joint of {robot.path}{suggest(name, robot.names)}"
            )
        if name in joints:
            raise ProfileError(file, f"line 1: joint {name!r} has two columns")
        joints.append(name)
        kept.append(index)
    if not joints:
        raise ProfileError(file, "line 1: no joint columns after t_s")
    return joints, kept


def read_columns(path: Path, robot: Robot) -> Columns:
    """Joint names, times and poses (degrees) from a CSV whose header is ``t_s, <joint>[_deg], ...``."""
    file = str(path)
    rows = list(_rows(path))
    if len(rows) < 3:
        raise ProfileError(file, "needs a header row and at least 2 rows of keyframes")
    header = [cell.strip() for cell in rows[0][1]]
    joints, kept = _header(file, header, robot)
    low_t, high_t = RANGES["t_s"]
    columns = Columns(joints, [], [], [])
    for line, row in rows[1:]:
        if len(row) != len(header):
            raise ProfileError(file, f"line {line} has {len(row)} columns, the header {len(header)}")
        try:
            values = [float(cell) for cell in row]
        except ValueError:
            raise ProfileError(file, f"line {line}: every cell must be a number") from None
        if not all(math.isfinite(v) for v in values):
            raise ProfileError(file, f"line {line}: numbers must be finite")
        t = values[0]
        if not low_t <= t <= high_t:
            raise ProfileError(file, f"line {line}: t_s is {t:.6g}; allowed {low_t:g}..{high_t:g}")
        if columns.times_s and not t - columns.times_s[-1] >= MIN_SPACING_S:
            raise ProfileError(
                file,
                f"line {line}: t_s ({t:.9g}) is not {MIN_SPACING_S:g} s or more after the line before's "
                f"({columns.times_s[-1]:.9g})",
            )
        pose = [values[k] for k in kept]
        for name, degrees in zip(joints, pose, strict=True):
            joint = robot.joint(name)
            low, high = math.degrees(joint.min_rad), math.degrees(joint.max_rad)
            if not low - 1e-9 <= degrees <= high + 1e-9:
                raise ProfileError(
                    file,
                    f"line {line}: {degrees:g} deg is outside the joint's limits {low:g}..{high:g} deg",
                    joint=name,
                )
        columns.times_s.append(t)
        columns.poses_deg.append(pose)
        columns.lines.append(line)
    return columns


def motion_from_csv(
    columns: Columns, source: Path, robot: Robot, out: Path, method: str, loop: bool, period_s: float | None
) -> MotionText:
    """A motion file's text from a CSV's keyframes (see :func:`read_columns`), fitted with ``method``."""
    return MotionText(
        name=out.stem,
        robot=os.path.relpath(resolve(Path(robot.path)), resolve(out).parent),
        joints=columns.joints,
        method=method,
        loop=loop,
        period_s=period_s,
        comments=[f"Imported from {source.name}: {len(columns.times_s)} keyframes of {len(columns.joints)} joints."],
        keyframes=[(t, pose, {}) for t, pose in zip(columns.times_s, columns.poses_deg, strict=True)],
    )


def reduced(columns: Columns, tolerance_deg: float, method: str, period_s: float | None) -> Columns:
    """The rows a curve of ``method`` needs to pass within ``tolerance_deg`` of every row (see
    :func:`motionkit.families.reduction.reduce_keyframes`)."""
    from motionkit.families.reduction import reduce_keyframes

    poses = np.radians(np.array(columns.poses_deg, dtype=np.float64))
    kept = reduce_keyframes(
        columns.times_s, poses, math.radians(tolerance_deg), method, period_s is not None, period_s
    ).tolist()
    return Columns(
        columns.joints,
        [columns.times_s[k] for k in kept],
        [columns.poses_deg[k] for k in kept],
        [columns.lines[k] for k in kept],
    )


@contextmanager
def lines_of(source: Path, written: Path, columns: Columns) -> Iterator[None]:
    """Errors about the motion file ``written`` (keyframe k, or the whole file) said of the CSV
    ``source`` and its lines instead: the user wrote the CSV, not the motion file."""
    try:
        yield
    except ProfileError as err:
        if err.file != str(written):
            raise
        where = ""
        if err.keyframe is not None and err.keyframe < len(columns.lines):
            where = f"line {columns.lines[err.keyframe]}: "
        raise ProfileError(str(source), where + err.message, joint=err.joint) from None
