"""Writing motion files: the text of the format :mod:`motionkit.profiles.motion` reads.

:func:`motionkit.profiles.write_motion` writes it, once it loads.

Numbers are written with ``repr``, the shortest text that reads back to the same float, so a
file written and read again holds exactly the values it was given.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any


def number(value: float) -> str:
    """A float as TOML, shortest round-tripping form ('-0.0' written as '0.0')."""
    text = repr(float(value))
    return "0.0" if text == "-0.0" else text


def string(value: str) -> str:
    """A string as a TOML basic string, escaped (every control character, DEL too)."""
    return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")  # JSON escapes are valid TOML


_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def comment(text: str) -> str:
    """One TOML comment line saying ``text``, its control characters (a newline too) escaped."""
    return "# " + _CONTROL.sub(lambda m: repr(m.group())[1:-1], text) if text else "#"


def array(values: Iterable[float]) -> str:
    """Numbers as a one-line TOML array."""
    return "[" + ", ".join(number(v) for v in values) + "]"


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def value(item: Any) -> str:
    """Any value of a parsed motion file as TOML text."""
    if isinstance(item, bool):
        return "true" if item else "false"
    if isinstance(item, int):
        return str(item)
    if isinstance(item, float):
        return number(item)
    if isinstance(item, str):
        return string(item)
    if isinstance(item, list):
        return "[" + ", ".join(value(v) for v in item) + "]"
    if isinstance(item, dict):
        keys = (k if _BARE_KEY.match(k) else string(k) for k in item)
        return "{ " + ", ".join(f"{k} = {value(v)}" for k, v in zip(keys, item.values(), strict=True)) + " }"
    raise TypeError(f"cannot write {type(item).__name__} as TOML")


def render_document(document: Mapping[str, Any], comments: Sequence[str], keyframe_comments: Mapping[int, str]) -> str:
    """A parsed keyframe or layered motion file ([motion], [[keyframe]] or [[layer]], and
    [timing] tables) as TOML text."""
    lines = [comment(c) for c in comments]
    lines.append("[motion]")
    lines += [f"{k} = {value(v)}" for k, v in document["motion"].items()]
    kind = "layer" if "layer" in document else "keyframe"
    for index, table in enumerate(document[kind]):
        lines.append("")
        if index in keyframe_comments:
            lines.append(comment(keyframe_comments[index]))
        lines.append(f"[[{kind}]]")
        lines += [f"{k} = {value(v)}" for k, v in table.items()]
    if "timing" in document:
        lines += ["", "[timing]"]
        for key, values in document["timing"].items():
            rows = [", ".join(number(v) for v in values[i : i + 6]) for i in range(0, len(values), 6)]
            lines += [f"{key} = [", *(f"    {row}," for row in rows), "]"]
    return "\n".join(lines) + "\n"


def _head(comments: Sequence[str], name: str, robot: str) -> list[str]:
    lines = [comment(c) for c in comments]
    return [*lines, "[motion]", f"name = {string(name)}", f"robot = {string(robot)}"]


@dataclass
class MotionText:
    """A motion file being written; ``keyframes`` rows are (t_s, pose_deg, extra keys)."""

    name: str
    robot: str
    joints: Sequence[str]
    method: str = "natural"
    loop: bool = False
    period_s: float | None = None
    comments: list[str] = field(default_factory=list)
    keyframes: list[tuple[float, Sequence[float], dict[str, str]]] = field(default_factory=list)
    keyframe_comments: dict[int, str] = field(default_factory=dict)

    def render(self) -> str:
        """The motion file's text."""
        lines = _head(self.comments, self.name, self.robot)
        lines.append(f"method = {string(self.method)}")
        lines.append(f"loop = {'true' if self.loop else 'false'}")
        if self.period_s is not None:
            lines.append(f"period_s = {number(self.period_s)}")
        lines.append("joints = [" + ", ".join(string(j) for j in self.joints) + "]")
        for index, (t, pose, extra) in enumerate(self.keyframes):
            lines.append("")
            if index in self.keyframe_comments:
                lines.append(comment(self.keyframe_comments[index]))
            lines += ["[[keyframe]]", f"t_s = {number(t)}", f"pose_deg = {array(pose)}"]
            lines += [f"{key} = {value}" for key, value in extra.items()]
        return "\n".join(lines) + "\n"


@dataclass
class SequenceText:
    """A sequence file being written; ``parts`` rows are (motion file, loops, transition_s,
    mirrored, crossfade_s)."""

    name: str
    robot: str
    parts: list[tuple[str, int, float | None, bool, float | None]]
    comments: list[str] = field(default_factory=list)

    def render(self) -> str:
        """The sequence file's text."""
        lines = _head(self.comments, self.name, self.robot)
        for motion, loops, transition, mirrored, fade in self.parts:
            lines += ["", "[[sequence]]", f"motion = {string(motion)}", f"loops = {loops}"]
            if transition is not None:
                lines.append(f"transition_s = {number(transition)}")
            if mirrored:
                lines.append("mirror = true")
            if fade is not None:
                lines.append(f"crossfade_s = {number(fade)}")
        return "\n".join(lines) + "\n"
