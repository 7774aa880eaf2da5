"""``motionkit import csv``: a time column and one column per joint, degrees, into a motion file."""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

from motionkit.errors import ProfileError
from motionkit.profiles.robot import Robot
from motionkit.profiles.schema import suggest
from motionkit.profiles.writer import MotionText


def read_columns(path: Path, robot: Robot) -> tuple[list[str], list[float], list[list[float]]]:
    """Joint names, times and poses (degrees) from a CSV whose header is ``t_s, <joint>[_deg], ...``."""
    file = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise ProfileError(file, "CSV file not found") from None
    except UnicodeDecodeError as err:
        raise ProfileError(file, f"not UTF-8 text (byte {err.start})") from None
    rows = [row for row in csv.reader(text.splitlines()) if any(cell.strip() for cell in row)]
    if len(rows) < 3:
        raise ProfileError(file, "needs a header row and at least 2 rows of keyframes")
    header = [cell.strip() for cell in rows[0]]
    if header[0] != "t_s":
        raise ProfileError(file, f"the first column must be t_s, not {header[0]!r}")
    joints = [name.removesuffix("_deg") for name in header[1:]]
    for name in joints:
        if name not in robot.names:
            raise ProfileError(file, f"column {name!r} is not a joint of {robot.path}{suggest(name, robot.names)}")
    if len(set(joints)) != len(joints):
        raise ProfileError(file, "a joint has two columns")
    times: list[float] = []
    poses: list[list[float]] = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ProfileError(file, f"line {line} has {len(row)} columns, the header {len(header)}")
        try:
            values = [float(cell) for cell in row]
        except ValueError:
            raise ProfileError(file, f"line {line}: every cell must be a number") from None
        if not all(math.isfinite(v) for v in values):
            raise ProfileError(file, f"line {line}: numbers must be finite")
        times.append(values[0])
        poses.append(values[1:])
    return joints, times, poses


def motion_from_csv(path: Path, robot: Robot, out: Path, method: str, loop: bool, period_s: float | None) -> MotionText:
    """A motion file's text from a CSV of keyframes (``t_s`` and one column of degrees a joint), fitted with
    ``method``."""
    joints, times, poses = read_columns(path, robot)
    return MotionText(
        name=out.stem,
        robot=os.path.relpath(Path(robot.path).resolve(), out.resolve().parent),
        joints=joints,
        method=method,
        loop=loop,
        period_s=period_s,
        comments=[f"Imported from {path.name}: {len(times)} keyframes of {len(joints)} joints."],
        keyframes=[(t, pose, {}) for t, pose in zip(times, poses, strict=True)],
    )
