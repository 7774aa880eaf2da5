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
from typing import Any

import numpy as np

from motionkit.curve import PiecewisePolynomial
from motionkit.errors import LimitError, ProfileError
from motionkit.files import resolve
from motionkit.limits import UNITS_DEG, Violation
from motionkit.profiles.layered import LayeredMotion
from motionkit.profiles.motion import Motion
from motionkit.profiles.sequence import SequenceMotion
from motionkit.profiles.writer import SequenceText, render_document
from motionkit.retime import Retiming, fit_to_limits, retime_along


@dataclass(frozen=True)
class RetimedFile:
    """A file to write: where, its text, and the motion's duration before and after."""

    path: Path
    text: str
    before_s: float
    result: Retiming | None  # None for a sequence, whose parts carry theirs


def _relative(robot: Path, folder: Path) -> str:
    return os.path.relpath(resolve(robot), folder)


def _untimed(loaded: Motion) -> PiecewisePolynomial:
    """The path a motion's [timing] table traverses: the motion loaded again without it."""
    from motionkit.profiles import TOP_KEYS
    from motionkit.profiles.motion import load_keyframe_motion
    from motionkit.profiles.schema import Section

    document = {key: value for key, value in loaded.document.items() if key != "timing"}
    return load_keyframe_motion(loaded.path, Section(document, str(loaded.path), "the motion file", TOP_KEYS)).curve()


def retimed_motion(loaded: Motion, target: Path, source_name: str) -> RetimedFile:
    """``loaded`` fitted to its limits, as the text of the motion file ``target``."""
    try:
        if loaded.eased:  # its own path: a refit at new times would be the method's, not the eases'
            untimed = loaded.curve() if loaded.timing is None else _untimed(loaded)
            result = retime_along(untimed, loaded.limits, loaded.times_s, loaded.poses_rad, loaded.period_s)
        else:
            result = fit_to_limits(
                loaded.times_s,
                loaded.poses_rad,
                loaded.limits,
                loaded.method,
                loaded.loop,
                loaded.period_s,
                **loaded.options,
            )
    except LimitError as err:
        raise _in_file_terms(err, loaded) from None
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
    return RetimedFile(target, render_document(document, comments, notes), before, result)


def _in_file_terms(err: LimitError, loaded: Motion | LayeredMotion) -> LimitError:
    """A retiming's LimitError said again in the file's degrees and keys."""
    v = err.violation
    if not isinstance(v, Violation):
        return err
    unit = UNITS_DEG[v.quantity]
    value = "unbounded" if math.isinf(v.value) else f"{math.degrees(v.value):.4g} {unit}"
    key = {
        "position": "min_deg/max_deg",
        "velocity": "max_velocity_deg_s",
        "acceleration": "max_acceleration_deg_s2",
        "jerk": "max_jerk_deg_s3",
    }[v.quantity]
    return LimitError(
        f"{loaded.path}: joint {v.joint}: {v.quantity} {value} at t={v.t_s:.3f} s, beyond its limit "
        f"{math.degrees(v.limit):.4g} {unit} ({key} in {loaded.robot.path.name}); {err.remedy}",
        v,
        err.remedy,
    )


def retimed_layered(loaded: LayeredMotion, target: Path, source_name: str) -> RetimedFile:
    """A layered motion's composition retimed along its own path (:func:`retime_along`), as the
    text of the layered file ``target``: its layers as they were, with a [timing] table (the
    paths it names rewritten relative to ``target``)."""
    from motionkit.files import beside

    untimed = loaded.path_curve if loaded.path_curve is not None else loaded.curve()
    try:
        result = retime_along(
            untimed,
            loaded.limits,
            source="with its layers",
            overshoot="time cannot cure a position beyond a limit: lower a layer's weight",
        )
    except LimitError as err:
        raise _in_file_terms(err, loaded) from None
    assert result.timing is not None
    document = json.loads(json.dumps(loaded.document))  # a deep copy of plain TOML data
    document.pop("timing", None)
    folder = target.parent
    document["motion"]["robot"] = _relative(loaded.robot.path, folder)
    document["motion"]["base"] = _relative(beside(loaded.path, document["motion"]["base"]), folder)
    for layer in document["layer"]:
        if "motion" in layer:
            layer["motion"] = _relative(beside(loaded.path, layer["motion"]), folder)
    document["timing"] = {"t_s": result.timing[0].tolist(), "path_s": result.timing[1].tolist()}
    before = loaded.curve().duration_s
    comments = [
        f"Retimed by `motionkit retime` from {source_name}: duration {before:g} s -> {result.duration_s:.6g} s.",
        "The layers are as they were: [timing] says when their composition is where (docs/formats.md).",
    ]
    return RetimedFile(target, render_document(document, comments, {}), before, None)


def _unique_name(source: Path, taken: set[str]) -> str:
    """``<stem>-retimed.toml``, or, where another part's file has that name already (parts of
    one stem in two folders), the folder's name before it, then a number."""
    for name in (f"{source.stem}-retimed.toml", f"{source.parent.name}-{source.stem}-retimed.toml"):
        if name not in taken:
            return name
    k = 2
    while f"{source.stem}-{k}-retimed.toml" in taken:
        k += 1
    return f"{source.stem}-{k}-retimed.toml"


def same_poses(before: SequenceMotion, after: Any) -> None:
    """ProfileError unless ``after`` plays the same parts as ``before``, in the same order, each
    through the same poses (only their timing may differ): a retimed sequence is proven so."""
    if not isinstance(after, SequenceMotion):
        raise ProfileError(str(after.path), "is not a sequence, and the motion retimed is")
    if len(before.parts) != len(after.parts):
        raise ProfileError(str(after.path), f"has {len(after.parts)} parts, the sequence retimed {len(before.parts)}")
    for index, (old, new) in enumerate(zip(before.parts, after.parts, strict=True)):
        a, b = old.motion, new.motion
        same = (
            isinstance(a, Motion)
            and isinstance(b, Motion)
            and a.joints == b.joints
            and a.poses_rad.shape == b.poses_rad.shape
            and bool(np.array_equal(a.poses_rad, b.poses_rad))
            and old.loops == new.loops
        )
        if not same:
            raise ProfileError(
                str(after.path), f"sequence entry {index} ({b.path.name}) is not {a.path.name} on a new timing"
            )


def retimed_sequence(loaded: SequenceMotion, target: Path) -> list[RetimedFile]:
    """Each keyframe part of ``loaded`` retimed into ``<part>-retimed.toml`` beside ``target``,
    then the sequence ``target`` playing them as ``loaded`` plays its parts (the moves between
    parts are planned again when it loads). Parts that are sequences themselves are refused."""
    files: dict[Path, RetimedFile] = {}
    names: dict[Path, str] = {}  # each part's source file -> the name of its retimed file
    parts: list[tuple[str, int, float | None, bool, float | None]] = []
    for index, part in enumerate(loaded.parts):
        if not isinstance(part.motion, Motion):
            raise ProfileError(str(loaded.path), f"sequence entry {index} is a sequence; retime it on its own first")
        source = resolve(part.motion.path)
        if source not in names:
            names[source] = _unique_name(source, set(names.values()))
        name = names[source]
        place = target.parent / name
        if place not in files:
            files[place] = retimed_motion(part.motion, place, part.motion.path.name)
        parts.append((name, part.loops, part.transition_s, part.mirror, part.crossfade_s))
    comments = [f"Retimed by `motionkit retime` from {loaded.path.name}: its parts, each fitted to its limits."]
    text = SequenceText(loaded.name, _relative(loaded.robot.path, target.parent), parts, comments).render()
    return [*files.values(), RetimedFile(target, text, loaded.curve().duration_s, None)]
