"""``motionkit retime`` as files: a motion retimed onto its limits, as the text of a motion file.

A keyframe motion becomes one file: its keyframes at new times, or (when the time-optimal timing
of its own path is shorter) its keyframes as they were with a ``[timing]`` table. A sequence
becomes its parts, each retimed and written beside it, and the sequence playing them.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

from motionkit.errors import LimitError, ProfileError
from motionkit.files import resolve
from motionkit.limits import Violation
from motionkit.profiles.motion import Motion
from motionkit.profiles.report import UNITS
from motionkit.profiles.sequence import SequenceMotion
from motionkit.profiles.writer import SequenceText, render_document
from motionkit.retime import Retiming, fit_to_limits


@dataclass(frozen=True)
class Retimed:
    """A file to write: where, its text, and the motion's duration before and after."""

    path: Path
    text: str
    before_s: float
    result: Retiming | None  # None for a sequence, whose parts carry theirs


def _relative(robot: Path, folder: Path) -> str:
    return os.path.relpath(resolve(robot), folder)


def retimed_motion(loaded: Motion, target: Path, source_name: str) -> Retimed:
    """``loaded`` fitted to its limits, as the text of the motion file ``target``."""
    try:
        result = fit_to_limits(
            loaded.times_s,
            loaded.poses_rad,
            loaded.limits,
            loaded.method,
            loaded.loop,
            loaded.period_s,
            **loaded.options,
        )
    except LimitError as err:  # said again in the file's degrees and keys
        v = err.violation
        if not isinstance(v, Violation):
            raise
        unit = UNITS[v.quantity]
        value = "unbounded" if math.isinf(v.value) else f"{math.degrees(v.value):.4g} {unit}"
        key = {
            "position": "min_deg/max_deg",
            "velocity": "max_velocity_deg_s",
            "acceleration": "max_acceleration_deg_s2",
            "jerk": "max_jerk_deg_s3",
        }[v.quantity]
        raise LimitError(
            f"{loaded.path}: joint {v.joint}: {v.quantity} {value} at t={v.t_s:.3f} s, beyond its limit "
            f"{math.degrees(v.limit):.4g} {unit} ({key} in {loaded.robot.path.name}); {err.remedy}",
            v,
            err.remedy,
        ) from None
    document = json.loads(json.dumps(loaded.document))  # a deep copy of plain TOML data
    document.pop("timing", None)
    before = loaded.curve().duration_s
    comments = [
        f"Retimed by `motionkit retime` from {source_name}: duration {before:g} s -> {result.duration_s:.6g} s",
        f"(uniform scaling would give {result.uniform_duration_s:.6g} s; lower bound {result.lower_bound_s:.6g} s).",
    ]
    notes: dict[int, str] = {}
    if result.timing is not None:  # the keyframes' own path, on the time-optimal timing found
        t, path = result.timing
        document["timing"] = {"t_s": t.tolist(), "path_s": path.tolist()}
        reached = ", ".join(f"{v:.4g}" for v in result.times_s.tolist())
        comments += [
            "The keyframes are as they were: their t_s now only shape the path. [timing] says when the",
            f"path is where (docs/formats.md); the keyframes are reached at {reached} s.",
        ]
    else:
        for table, t_new in zip(document["keyframe"], result.times_s.tolist(), strict=True):
            table["t_s"] = t_new
        if result.period_s is not None:
            document["motion"]["period_s"] = result.period_s
        comments.append("Keyframe times were moved so the exact limit check passes; poses and options are unchanged.")
        notes = {k: f"t_s was {t:g}" for k, t in enumerate(loaded.times_s.tolist())}
    document["motion"]["robot"] = _relative(loaded.robot.path, target.parent)
    return Retimed(target, render_document(document, comments, notes), before, result)


def retimed_sequence(loaded: SequenceMotion, target: Path) -> list[Retimed]:
    """Each keyframe part of ``loaded`` retimed into ``<part>-retimed.toml`` beside ``target``,
    then the sequence ``target`` playing them as ``loaded`` plays its parts (the moves between
    parts are planned again when it loads). Parts that are sequences themselves are refused."""
    files: dict[Path, Retimed] = {}
    parts: list[tuple[str, int, float | None]] = []
    for index, part in enumerate(loaded.parts):
        if not isinstance(part.motion, Motion):
            raise ProfileError(str(loaded.path), f"sequence entry {index} is a sequence; retime it on its own first")
        name = f"{part.motion.path.stem}-retimed.toml"
        place = target.parent / name
        if place not in files:
            files[place] = retimed_motion(part.motion, place, part.motion.path.name)
        parts.append((name, part.loops, part.transition_s))
    comments = [f"Retimed by `motionkit retime` from {loaded.path.name}: its parts, each fitted to its limits."]
    text = SequenceText(loaded.name, _relative(loaded.robot.path, target.parent), parts, comments).render()
    return [*files.values(), Retimed(target, text, loaded.curve().duration_s, None)]
