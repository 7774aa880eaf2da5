"""Layered motions: a base motion with layers on top, as an animator stacks them.

```toml
[motion]
name = "walk-and-look"
robot = "robot.toml"
base = "tripod.toml"         # the motion (keyframes, a sequence, or layered itself) underneath

[[layer]]
motion = "look.toml"         # relative to this file
mode = "override"            # add (on top of what is below) or override (takes the joints over)
mask = ["pan"]               # optional: only these of the layer's joints
offset_s = 0.5               # when the layer starts, on the base's clock
fade_in_s = 0.3              # override: eased in from its start and out to its end
fade_out_s = 0.3
weight = 1.0

[[layer]]
oscillator = { joints = ["tilt"], amplitude_deg = 2.0, period_s = 4.0, phase_deg = 0.0 }
mode = "add"                 # a procedural layer: a sine (or noise = {joints, amplitude_deg,
                             # smoothness_s, period_s, seed}), a loop
```

An ``add`` layer from a motion file adds its offset from its own first pose (``relative =
false`` adds the angles as they are). The composition is exact (:mod:`motionkit.compose`), so
``check`` proves the composed motion and names the first layer that breaks a limit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from motionkit.compose import Layer, LayerReport, as_joint_curve, check_layers, compose, delta, noise, oscillator
from motionkit.curve import FloatArray, JointCurve, PiecewisePolynomial
from motionkit.errors import InputError
from motionkit.files import beside, resolve
from motionkit.profiles.motion import Named, Playable, resolve_robot
from motionkit.profiles.schema import Section

LAYERED_MOTION_KEYS = ("name", "robot", "base")
LAYER_KEYS = (
    "motion",
    "oscillator",
    "noise",
    "mode",
    "mask",
    "offset_s",
    "fade_in_s",
    "fade_out_s",
    "weight",
    "relative",
    "ease",
)
OSCILLATOR_KEYS = ("joints", "amplitude_deg", "period_s", "phase_deg")
NOISE_KEYS = ("joints", "amplitude_deg", "smoothness_s", "period_s", "seed")
MAX_LAYERS = 64


@dataclass(frozen=True, eq=False)
class LayeredMotion(Named, Playable):
    """A base motion with layers: the composed curve, and what each layer is."""

    base: Any  # the loaded motion underneath
    layers: tuple[Layer, ...]
    fitted: PiecewisePolynomial = field(repr=False)
    document: Mapping[str, Any] = field(default_factory=dict, repr=False)  # the parsed file, for rewriting it
    # a [timing] table (written by ``motionkit retime``): the composition's path on these times
    timing: tuple[FloatArray, FloatArray] | None = field(default=None, repr=False)
    path_curve: PiecewisePolynomial | None = field(default=None, repr=False)  # the composition, untimed

    @property
    def loop(self) -> bool:
        """Whether the composed motion loops (a looping base under looping layers)."""
        return self.fitted.periodic

    def layer_report(self) -> LayerReport:
        """The exact check layer by layer: the first that breaks a limit, if one does."""
        return check_layers(self.base.named(), self.layers, self.robot.limits(self.joints))


def _names(section: Section, key: str, raw: object) -> tuple[str, ...]:
    if not isinstance(raw, list) or not raw or not all(isinstance(n, str) for n in raw):
        section.fail(f"{key} must be a list of joint names")
    return tuple(raw)


def _procedural(entry: Section, kind: str, robot_names: tuple[str, ...]) -> JointCurve:
    keys = OSCILLATOR_KEYS if kind == "oscillator" else NOISE_KEYS
    table = Section(entry.raw(kind), entry.file, f"{entry.where} {kind}", keys)
    joints = _names(table, "joints", table.raw("joints"))
    unknown = next((n for n in joints if n not in robot_names), None)
    if unknown is not None:
        table.fail(f"joint {unknown!r} is not a joint of the robot")
    amplitude = math.radians(table.number("amplitude_deg"))
    period = table.positive("period_s")
    try:
        if kind == "oscillator":
            phase = math.radians(table.number("phase_deg")) if table.has("phase_deg") else 0.0
            return oscillator(joints, amplitude, period, phase)
        return noise(joints, amplitude, table.positive("smoothness_s"), period, table.integer("seed", 0))
    except InputError as err:
        table.fail(str(err.args[0]))


def load_layered(
    path: Path, top: Section, stack: tuple[Path, ...], memo: dict[Path, Any] | None = None
) -> LayeredMotion:
    """A layered file's motion: its base and layer motions loaded (recursively, as a
    sequence's parts are), composed exactly."""
    from motionkit.profiles import load_any

    motion = Section(top.raw("motion"), str(path), "[motion]", LAYERED_MOTION_KEYS)
    robot = resolve_robot(motion, path)

    def part(section: Section, key: str) -> Any:
        target = beside(path, section.string(key))
        if target in stack or target == resolve(path):
            chain = " -> ".join(p.name for p in (*stack, path, target))
            section.fail(f"the motion refers to itself: {chain}")
        inner = load_any(target, (*stack, resolve(path)), memo=memo)
        if resolve(inner.robot.path) != resolve(robot.path):
            section.fail(f"{section.string(key)} is for robot {inner.robot.path}, this motion for {robot.path}")
        return inner

    if not motion.has("base"):
        motion.fail('a motion with [[layer]] tables names its base = "..." motion')
    base = part(motion, "base")
    tables = top.tables("layer")
    if len(tables) > MAX_LAYERS:
        top.fail(f"{len(tables)} [[layer]] tables; at most {MAX_LAYERS}")
    layers: list[Layer] = []
    for index, table in enumerate(tables):
        entry = Section(table, str(path), f"[[layer]] {index}", LAYER_KEYS)
        sources = [k for k in ("motion", "oscillator", "noise") if entry.has(k)]
        if len(sources) != 1:
            entry.fail('a layer is one of motion = "...", oscillator = {...} or noise = {...}')
        mode = entry.string("mode", "add")
        if mode not in ("add", "override"):
            entry.fail(f"mode must be add or override, got {mode!r}")
        if sources[0] == "motion":
            loaded = part(entry, "motion")
            curve = as_joint_curve(loaded)
            name = entry.string("motion")
            if mode == "add" and entry.boolean("relative", True):
                curve = delta(curve)
        else:
            curve = _procedural(entry, sources[0], robot.names)
            name = sources[0]
        mask = _names(entry, "mask", entry.raw("mask")) if entry.has("mask") else None
        layers.append(
            Layer(
                curve,
                mode,
                entry.number("weight") if entry.has("weight") else 1.0,
                mask,
                entry.number("offset_s") if entry.has("offset_s") else 0.0,
                entry.number("fade_in_s") if entry.has("fade_in_s") else 0.0,
                entry.number("fade_out_s") if entry.has("fade_out_s") else 0.0,
                entry.string("ease", "minjerk"),
                f"[[layer]] {index} ({name})",
            )
        )
    if not layers:
        motion.fail("a layered motion needs at least one [[layer]] table")
    try:
        composed = compose(base.named(), layers)
    except InputError as err:
        motion.fail(str(err.args[0]))
    played, timing = composed.curve, None
    if top.has("timing"):
        from motionkit.profiles.motion import read_timing
        from motionkit.topp import compose as timed
        from motionkit.topp import path_time

        timing = read_timing(top, str(path), played, None)
        played = timed(played, path_time(*timing, played.periodic), played.periodic)
    return LayeredMotion(
        motion.string("name"),
        path,
        robot,
        composed.joints,
        base,
        tuple(layers),
        played,
        top.data,
        timing,
        composed.curve,
    )


def is_layered(top: Section) -> bool:
    """Whether a motion file is layered (it has ``[[layer]]`` tables)."""
    return bool(top.tables("layer"))
