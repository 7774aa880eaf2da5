"""Sequences: other motions played one after another (stand, walk x4, sit), joined smoothly.

Where one part ends in the state (pose, velocity, acceleration) the next starts in, they join
directly. Elsewhere a move of the move generator (:mod:`motionkit.moves`) goes from one state to
the other: C2 at both ends, within the limits, as short as they allow, or ``transition_s`` long
where the file gives that and the limits allow it (longer where they do not).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from motionkit.compose import crossfade, mirror
from motionkit.curve import JointCurve, PiecewisePolynomial, join
from motionkit.errors import InputError, LimitError, ProfileError
from motionkit.files import beside, resolve
from motionkit.limits import JointLimits
from motionkit.moves import JointState, MoveGenerator
from motionkit.profiles.motion import Named, Playable, resolve_robot
from motionkit.profiles.schema import Section

SEQUENCE_MOTION_KEYS = ("name", "robot")
PART_KEYS = ("motion", "loops", "transition_s", "mirror", "crossfade_s")
_SAME_STATE = 1e-9
MAX_NESTING = 32  # sequence files that may lead, one naming the next, to a motion
MAX_SEGMENTS = 100_000  # a sequence's curve, loops unrolled: bounds the memory and the exact check's time


@dataclass(frozen=True)
class Part:
    """One part of a sequence: a motion (or sequence), its loops, and the transition into it (seconds; None:
    planned)."""

    motion: Any  # a loaded motion: keyframes, a sequence or layered
    loops: int
    transition_s: float | None
    mirror: bool = False  # played left for right (robot.toml's mirror pairs)
    mirrored: PiecewisePolynomial | None = field(default=None, repr=False)
    crossfade_s: float | None = None  # blended in over this long before the part before ends

    def curve(self) -> PiecewisePolynomial:
        """The part's curve, mirrored where it says so."""
        return self.mirrored if self.mirrored is not None else self.motion.curve()


@dataclass(frozen=True, eq=False)
class SequenceMotion(Named, Playable):
    """A sequence of motions as one open curve."""

    parts: tuple[Part, ...]
    fitted: PiecewisePolynomial = field(repr=False)
    loop: bool = False


def _part_curves(parts: list[Part], joints: tuple[str, ...]) -> list[PiecewisePolynomial]:
    """Each part's curve over the sequence's ``joints``, loops unrolled. A joint a part does not
    name holds where the sequence last put it, or, before the first part that names it, where
    that part starts it (so it moves only in the transitions, and only where a part asks)."""
    named = []
    for part in parts:
        curve = part.curve()
        named.append((part.motion.joints, curve.unrolled(part.loops) if curve.periodic else curve))
    hold: dict[str, float] = {}
    for names, curve in reversed(named):  # before any part names a joint: where the first one starts it
        hold.update(zip(names, curve(curve.start_s)[0].tolist(), strict=True))
    curves = []
    for names, curve in named:
        curves.append(JointCurve(curve, names).on(joints, np.array([hold[j] for j in joints])))
        hold.update(zip(names, curve(curve.end_s)[0].tolist(), strict=True))
    return curves


def _transition(
    generator: MoveGenerator, limits: JointLimits, before: JointState, after: JointState, duration_s: float | None
) -> PiecewisePolynomial | None:
    """The move from one part into the next. Where a part itself breaks a velocity or
    acceleration limit, a state it is in may be one no move within the limits can reach; then
    the move is planned within limits widened just enough to hold both states, so the sequence
    still loads and the exact check reports the part's breach (exit 1, as for the part alone)."""
    try:
        return generator.move(before, after, duration_s)
    except LimitError:
        speed = np.maximum(np.abs(before.velocities_rad_s), np.abs(after.velocities_rad_s))
        push = np.maximum(np.abs(before.accelerations_rad_s2), np.abs(after.accelerations_rad_s2))
        if np.all(speed <= limits.max_velocity_rad_s) and np.all(push <= limits.max_acceleration_rad_s2):
            raise  # both states are within the limits: the limits themselves leave no way
        failed = LimitError("no move reaches both states")
        for margin in (1.25, 2.0, 4.0):  # as little as lets the move generator reach both states
            widened = replace(
                limits,
                max_velocity_rad_s=np.maximum(limits.max_velocity_rad_s, margin * speed),
                max_acceleration_rad_s2=np.maximum(limits.max_acceleration_rad_s2, margin * push),
            )
            try:
                return MoveGenerator(widened).move(before, after, duration_s)
            except LimitError as err:
                failed = err
        raise failed from None


def _assemble(path: Path, parts: list[Part], joints: tuple[str, ...], limits: JointLimits) -> PiecewisePolynomial:
    pieces: list[PiecewisePolynomial] = []
    generator = MoveGenerator(limits)
    for index, (part, curve) in enumerate(zip(parts, _part_curves(parts, joints), strict=True)):
        repeats = 1 if part.motion.loop else part.loops
        for repeat in range(repeats):
            if pieces and part.crossfade_s is not None and repeat == 0:
                so_far = join(pieces)
                try:
                    faded = crossfade(JointCurve(so_far, joints), JointCurve(curve, joints), part.crossfade_s)
                except InputError as err:
                    raise ProfileError(str(path), f"sequence entry {index}: {err.args[0]}") from None
                pieces = [faded.curve]
                continue
            if pieces:
                before, after = JointState.of(pieces[-1], pieces[-1].end_s), JointState.of(curve, curve.start_s)
                if np.abs(before.as_array() - after.as_array()).max() > _SAME_STATE:
                    try:
                        move = _transition(generator, limits, before, after, part.transition_s)
                    except LimitError as err:
                        raise ProfileError(str(path), f"sequence entry {index}: {err}") from None
                    if move is not None:
                        pieces.append(move)
            pieces.append(curve)
    return join(pieces)


def load_sequence(
    path: Path, top: Section, stack: tuple[Path, ...], memo: dict[Path, Any] | None = None
) -> SequenceMotion:
    """A sequence file's motion: its parts loaded (recursively, ``stack`` guarding against cycles
    and depth, ``memo`` loading each file once) and joined by moves."""
    from motionkit.profiles import load_any  # the loader that handles both kinds, recursively

    motion = Section(top.raw("motion"), str(path), "[motion]", SEQUENCE_MOTION_KEYS)
    robot = resolve_robot(motion, path)
    parts: list[Part] = []
    for index, table in enumerate(top.tables("sequence")):
        entry = Section(table, str(path), f"[[sequence]] {index}", PART_KEYS)
        target = beside(path, entry.string("motion"))
        if target in stack or target == resolve(path):
            chain = " -> ".join(p.name for p in (*stack, path, target))
            entry.fail(f"the sequence refers to itself: {chain}")
        if len(stack) + 1 >= MAX_NESTING:
            chain = " -> ".join(p.name for p in (*stack[:2], path))
            entry.fail(
                f"sequences nest more than {MAX_NESTING} deep ({chain} ...): at most {MAX_NESTING} sequence files "
                "may lead to a motion"
            )
        loops = entry.integer("loops", 1)
        inner = load_any(target, (*stack, resolve(path)), memo=memo)
        if resolve(inner.robot.path) != resolve(robot.path):
            entry.fail(f"{entry.string('motion')} is for robot {inner.robot.path}, this sequence for {robot.path}")
        mirrored = None
        if entry.has("mirror") and entry.boolean("mirror"):
            try:
                mirrored = mirror(inner.named(), robot.mirroring()).curve
            except InputError as err:
                entry.fail(str(err.args[0]))
        fade = entry.optional_positive("crossfade_s")
        if fade is not None and entry.has("transition_s"):
            entry.fail("a part is reached by a transition_s move or a crossfade_s blend, not both")
        if fade is not None and not parts:
            entry.fail("crossfade_s blends a part into the one before it: the first part has none")
        parts.append(Part(inner, loops, entry.optional_positive("transition_s"), mirrored is not None, mirrored, fade))
    if not parts:
        motion.fail("a sequence needs at least one [[sequence]] table")
    segments = sum((part.curve().breakpoints_s.size - 1) * part.loops for part in parts)
    if segments > MAX_SEGMENTS:
        motion.fail(
            f"the sequence would be {segments:,} curve segments long, more than {MAX_SEGMENTS:,}; "
            "play fewer loops, or loop the sequence where it is played"
        )
    # every joint some part names, in the order the parts first name them
    joints = tuple(dict.fromkeys(j for part in parts for j in part.motion.joints))
    limits = robot.limits(joints)
    return SequenceMotion(
        motion.string("name"), path, robot, joints, tuple(parts), _assemble(path, parts, joints, limits)
    )


def is_sequence(top: Section) -> bool:
    """Whether a motion file is a sequence (it has ``[[sequence]]`` tables)."""
    return bool(top.tables("sequence"))
