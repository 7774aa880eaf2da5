"""Motion files: keyframes with an interpolation method, or a sequence of other motions.

Files are in degrees and seconds; a loaded :class:`Motion` is in radians and seconds.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from motionkit.curve import FloatArray, JointCurve, PiecewisePolynomial
from motionkit.errors import InputError, ProfileError
from motionkit.families import METHODS, interpolate
from motionkit.families.keyframes import MIN_SPACING_S
from motionkit.files import beside
from motionkit.limits import JointLimits
from motionkit.profiles.robot import Robot, load_robot
from motionkit.profiles.schema import Section, suggest
from motionkit.retime import PATH_METHODS
from motionkit.topp import compose, path_time

# The methods whose keys may be eased: global ones (their runs between eased segments refitted at
# rest there) and local cubic ones (their own segments, the tangent at such a key set to 0).
GLOBAL_EASED = ("natural", "clamped", "not-a-knot", "hermite", "quintic", "linear")
LOCAL_EASED = ("catmull-rom", "kochanek-bartels", "bezier", "monotone")
EASED_METHODS = GLOBAL_EASED + LOCAL_EASED
# File options, in degrees, and the methods that take them (at [motion] level / per keyframe).
MOTION_OPTIONS = {
    "tension": ("catmull-rom", "kochanek-bartels"),
    "continuity": ("kochanek-bartels",),
    "bias": ("kochanek-bartels",),
    "clamp_overshoot": ("bezier",),
    "end_velocities_deg_s": ("clamped",),
}
KEYFRAME_OPTIONS = {
    "tension": ("kochanek-bartels",),
    "continuity": ("kochanek-bartels",),
    "bias": ("kochanek-bartels",),
    "velocity_deg_s": ("hermite", "quintic"),
    "acceleration_deg_s2": ("quintic",),
    "handle_out_deg": ("bezier",),
    "handle_in_deg": ("bezier",),
    "ease": EASED_METHODS,
}
# A keyframe's ``ease``: the segment to the next keyframe eased (from rest to rest), or held.
KEY_EASES = ("minjerk", "linear", "ease-in-out", "cartoon", "hold")
MOTION_KEYS = ("name", "robot", "method", "loop", "period_s", "joints", *MOTION_OPTIONS)
# A Cartesian keyframe: a link's place (and optionally its orientation, or one axis pointing),
# resolved into joint angles by inverse kinematics on the robot's URDF when the file loads.
CARTESIAN_KEYS = ("link", "xyz_m", "rpy_deg", "axis", "look_at_m", "direction")
KEYFRAME_KEYS = ("t_s", "pose_deg", *KEYFRAME_OPTIONS, *CARTESIAN_KEYS)
TIMING_KEYS = ("t_s", "path_s")


@dataclass(frozen=True, eq=False)
class Named:
    """What names a loaded motion: its name, its file, its robot and the joints it moves."""

    name: str
    path: Path
    robot: Robot
    joints: tuple[str, ...]


class Playable:
    """What every loaded motion offers: its curve, its joints' limits, its duration."""

    fitted: PiecewisePolynomial
    robot: Robot
    joints: tuple[str, ...]

    def curve(self) -> PiecewisePolynomial:
        """The fitted curve of every joint (radians, seconds)."""
        return self.fitted

    def named(self) -> JointCurve:
        """The fitted curve with the names of the joints its columns drive."""
        return JointCurve(self.fitted, self.joints)

    @property
    def limits(self) -> JointLimits:
        """The limits of the motion's joints, in its joint order."""
        return self.robot.limits(self.joints)

    @property
    def duration_s(self) -> float:
        """Seconds from the first to the last pose (one period of a loop)."""
        return self.fitted.duration_s


@dataclass(frozen=True, eq=False)
class Motion(Named, Playable):
    """A motion from keyframes: its robot, joints, method and the curve fitted through them."""

    method: str
    loop: bool
    period_s: float | None
    times_s: FloatArray
    poses_rad: FloatArray
    options: Mapping[str, Any] = field(repr=False)
    fitted: PiecewisePolynomial = field(repr=False)
    document: Mapping[str, Any] = field(repr=False)  # the parsed file, for rewriting it
    # a [timing] table: the keyframes' path traversed on these (times, path times); see motionkit.topp
    timing: tuple[FloatArray, FloatArray] | None = field(default=None, repr=False)

    @property
    def eased(self) -> bool:
        """Whether a keyframe eases its segment (the curve is then not the method's alone)."""
        return any("ease" in table for table in self.document.get("keyframe", ()))

    @property
    def reached_s(self) -> FloatArray:
        """When each keyframe pose is reached: its ``t_s``, or with a ``[timing]`` table the time
        at which the path reaches that ``t_s``."""
        if self.timing is None:
            return self.times_s
        t, path = self.timing
        result: FloatArray = t[np.searchsorted(path, self.times_s)]
        return result


class _Reader:
    """State while reading one motion file: its path, its joints, its robot."""

    def __init__(self, path: Path, robot: Robot, joints: tuple[str, ...]) -> None:
        self.path, self.file, self.robot, self.joints = path, str(path), robot, joints
        self._description: Any = None

    def description(self, section: Section) -> Any:
        """The robot's URDF, parsed once (for Cartesian keyframes); fails where it has none."""
        if self._description is None:
            from motionkit.kinematics import load_urdf

            if self.robot.urdf is None:
                section.fail(
                    "link = ... makes a Cartesian keyframe, resolved on the robot's URDF: "
                    f'{self.robot.path} names no urdf = "..."'
                )
            try:
                self._description = load_urdf(self.robot.urdf)
            except InputError as err:
                section.fail(str(err))
        return self._description

    def triple(self, section: Section, key: str) -> FloatArray:
        """Three numbers, e.g. ``xyz_m = [0.1, 0.0, 0.2]``."""
        value = section.raw(key)
        if not isinstance(value, list) or len(value) != 3:
            section.fail(f"{key} must be an array of 3 numbers")
        return np.array([section.as_number(v, key) for v in value])

    def cartesian(self, section: Section, previous: FloatArray | None) -> FloatArray:
        """A Cartesian keyframe's pose: the motion's joints that ``pose_deg`` names (a table) as
        given, the others solved so the link meets the keyframe's target, starting from the
        previous keyframe's pose (the robot's other joints at 0), within the robot's limits."""
        from motionkit.cartesian import solve_place, target_of

        description = self.description(section)
        fixed: dict[str, float] = {}
        if section.has("pose_deg"):
            given = section.raw("pose_deg")
            if not isinstance(given, dict):
                section.fail(
                    "pose_deg on a Cartesian keyframe is a table of the joints held as given (the rest are solved)"
                )
            for name, value in given.items():
                if name not in self.joints:
                    section.fail(f"pose_deg names {name!r}, which the motion does not move{suggest(name, self.joints)}")
                fixed[name] = math.radians(section.as_number(value, "pose_deg", joint=name))
        urdf_joints = {j.name for j in description.movable}
        free = [name for name in self.joints if name not in fixed and name in urdf_joints]
        if not free:
            section.fail(
                "every joint of a Cartesian keyframe is held by pose_deg (or is not in the URDF): none to solve for"
            )
        seed = {name: 0.0 for name in urdf_joints if name not in self.joints}  # joints the motion does not move
        for j, name in enumerate(self.joints):
            joint = self.robot.joint(name)
            start = previous[j] if previous is not None else min(max(0.0, joint.min_rad), joint.max_rad)
            seed[name] = fixed.get(name, float(start))
        triples = {key: self.triple(section, key) if section.has(key) else None for key in CARTESIAN_KEYS[1:]}
        try:
            target = target_of(section.string("link"), **triples)
            solved = solve_place(description, self.robot, seed, target, free)
        except InputError as err:
            section.fail(str(err))
        return np.array([fixed.get(name, solved.get(name, seed[name])) for name in self.joints])

    def vector(self, section: Section, key: str, value: object, scalar_ok: bool) -> FloatArray:
        """Per-joint degrees: an array in ``joints`` order, a table by joint name, or (where
        allowed) one number for every joint."""
        count = len(self.joints)
        if scalar_ok and isinstance(value, int | float) and not isinstance(value, bool):
            return np.full(count, section.as_number(value, key))
        if isinstance(value, list):
            if len(value) != count:
                section.fail(f"{key} has {len(value)} values for {count} joints ({', '.join(self.joints)})")
            return np.array([section.as_number(v, key, joint=j) for v, j in zip(value, self.joints, strict=True)])
        if isinstance(value, dict):
            for name in value:
                if name not in self.joints:
                    section.fail(f"{key} names unknown joint {name!r}{suggest(name, self.joints)}")
            missing = [j for j in self.joints if j not in value]
            if missing:
                section.fail(f"{key} gives no value for joint {missing[0]!r}", joint=missing[0])
            return np.array([section.as_number(value[j], key, joint=j) for j in self.joints])
        kinds = "a number, an array or a table by joint name" if scalar_ok else "an array or a table by joint name"
        section.fail(f"{key} must be {kinds}")


def _joints(section: Section, robot: Robot) -> tuple[str, ...]:
    if not section.has("joints"):
        return robot.names
    value = section.raw("joints")
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        section.fail("joints must be a non-empty array of joint names")
    seen: set[str] = set()
    for name in value:
        if name not in robot.names:
            section.fail(f"joints names {name!r}, which {robot.path} does not have{suggest(name, robot.names)}")
        if name in seen:
            section.fail(f"joint {name!r} is listed twice in joints", joint=name)
        seen.add(name)
    return tuple(value)


def _check_options(
    section: Section, table: Mapping[str, object], options: Mapping[str, tuple[str, ...]], method: str
) -> None:
    for key in table:
        takers = options.get(key)
        if takers is not None and method not in takers:
            section.fail(f"{key} is an option of {', '.join(takers)}; method {method!r} does not take it")


def _keyframes(reader: _Reader, top: Section, method: str) -> tuple[FloatArray, FloatArray, list[Section]]:
    tables = top.tables("keyframe")
    if len(tables) < 2:
        top.fail(f"a motion needs at least 2 [[keyframe]] tables, found {len(tables)}")
    times: list[float] = []
    poses: list[FloatArray] = []
    sections: list[Section] = []
    for k, table in enumerate(tables):
        section = Section(table, reader.file, f"[[keyframe]] {k}", KEYFRAME_KEYS, keyframe=k)
        _check_options(section, section.data, KEYFRAME_OPTIONS, method)
        t = section.number("t_s")
        if times and not t > times[-1]:
            section.fail(f"t_s ({t:g}) is not after keyframe {k - 1} ({times[-1]:g})")
        if times and t - times[-1] < MIN_SPACING_S:
            section.fail(f"t_s ({t:.9g}) is {t - times[-1]:.3g} s after keyframe {k - 1}; at least {MIN_SPACING_S:g} s")
        if section.has("link"):
            pose = reader.cartesian(section, poses[-1] if poses else None)
        else:
            for key in CARTESIAN_KEYS[1:]:
                if section.has(key):
                    section.fail(f'{key} is a key of a Cartesian keyframe, which names its link = "..."')
            pose = np.radians(reader.vector(section, "pose_deg", section.raw("pose_deg"), scalar_ok=False))
        for j, name in enumerate(reader.joints):
            joint = reader.robot.joint(name)
            if not joint.min_rad - 1e-12 <= pose[j] <= joint.max_rad + 1e-12:
                section.fail(
                    f"pose {math.degrees(pose[j]):g} deg is outside the joint's limits "
                    f"{math.degrees(joint.min_rad):g}..{math.degrees(joint.max_rad):g} deg",
                    joint=name,
                )
        times.append(t)
        poses.append(pose)
        sections.append(section)
    return np.array(times), np.array(poses), sections


def _per_keyframe(reader: _Reader, sections: list[Section], key: str, to_rad: bool) -> FloatArray | None:
    """A per-keyframe vector option: on every keyframe or on none."""
    given = [s for s in sections if s.has(key)]
    if not given:
        return None
    if len(given) != len(sections):
        missing = next(s for s in sections if not s.has(key))
        missing.fail(f"{key} is given on other keyframes but not on this one; give it on all or none")
    rows = [reader.vector(s, key, s.raw(key), scalar_ok=True) for s in sections]
    array = np.array(rows)
    return np.radians(array) if to_rad else array


def _method_options(
    reader: _Reader, motion: Section, sections: list[Section], method: str, loop: bool
) -> dict[str, Any]:
    options: dict[str, Any] = {}
    if method == "catmull-rom" and motion.has("tension"):
        options["tension"] = motion.number("tension")
    if method == "kochanek-bartels":
        for key in ("tension", "continuity", "bias"):
            default = motion.number(key) if motion.has(key) else 0.0
            values = [s.number(key) if s.has(key) else default for s in sections]
            options[key] = np.array(values)[:, None]
    if method == "bezier":
        if motion.has("clamp_overshoot"):
            options["clamp_overshoot"] = motion.boolean("clamp_overshoot")
        options.update(_handles(reader, sections, loop))
    if method == "clamped" and motion.has("end_velocities_deg_s"):
        pair = motion.raw("end_velocities_deg_s")
        if not isinstance(pair, list) or len(pair) != 2:
            motion.fail("end_velocities_deg_s must be [start, end], each a number, an array or a table by joint")
        options["end_velocities_rad_s"] = tuple(
            np.radians(reader.vector(motion, "end_velocities_deg_s", v, scalar_ok=True)) for v in pair
        )
    if method in ("hermite", "quintic"):
        velocities = _per_keyframe(reader, sections, "velocity_deg_s", to_rad=True)
        if velocities is None and method == "hermite":
            sections[0].fail("method 'hermite' needs velocity_deg_s on every keyframe")
        if velocities is not None:
            options["velocities_rad_s"] = velocities
    if method == "quintic":
        accelerations = _per_keyframe(reader, sections, "acceleration_deg_s2", to_rad=True)
        if accelerations is not None:
            options["accelerations_rad_s2"] = accelerations
    return options


def _handles(reader: _Reader, sections: list[Section], loop: bool) -> dict[str, Any]:
    """Bezier handles: segment i leaves keyframe i by its handle_out and reaches i+1 by its
    handle_in. An eased segment has none (the ease shapes it): the straight line's thirds stand
    in for them, for the family's sake."""
    if not any(s.has("handle_out_deg") or s.has("handle_in_deg") for s in sections):
        return {}
    count = len(sections)
    segments = count if loop else count - 1
    handles = []
    for i in range(segments):
        leave, reach = sections[i], sections[(i + 1) % count]
        if leave.has("ease"):
            for section, key in ((leave, "handle_out_deg"), (reach, "handle_in_deg")):
                if section.has(key):
                    section.fail(
                        f"{key} shapes a segment that is eased (ease = {leave.string('ease')!r}): give it none"
                    )
            ends = [reader.vector(s, "pose_deg", s.raw("pose_deg"), scalar_ok=False) for s in (leave, reach)]
            handles.append([(2 * ends[0] + ends[1]) / 3, (ends[0] + 2 * ends[1]) / 3])
            continue
        for section, key in ((leave, "handle_out_deg"), (reach, "handle_in_deg")):
            if not section.has(key):
                section.fail(f"{key} is missing; with handles, every segment that is not eased needs both")
        handles.append(
            [
                reader.vector(leave, "handle_out_deg", leave.raw("handle_out_deg"), scalar_ok=False),
                reader.vector(reach, "handle_in_deg", reach.raw("handle_in_deg"), scalar_ok=False),
            ]
        )
    return {"handles_rad": np.radians(np.array(handles))}


def _eases(sections: list[Section], loop: bool) -> list[str | None] | None:
    """Each keyframe's ``ease`` (None where it has none), or None if none has one."""
    if not any(s.has("ease") for s in sections):
        return None
    eases: list[str | None] = []
    for k, section in enumerate(sections):
        if not section.has("ease"):
            eases.append(None)
            continue
        ease = section.string("ease")
        if ease not in KEY_EASES:
            section.fail(f"ease {ease!r} is not one of {', '.join(KEY_EASES)}{suggest(ease, KEY_EASES)}")
        if k == len(sections) - 1 and not loop:
            section.fail("ease on the last keyframe: it eases the segment to the next one, and there is none")
        eases.append(ease)
    return eases


# One piece of an eased curve: the keyframe (unrolled) it starts from, its time after that key, its
# length, and its coefficients (local power basis, one segment).
_Segment = tuple[int, float, float, FloatArray]


def _eased(
    times: FloatArray,
    poses: FloatArray,
    method: str,
    options: Mapping[str, Any],
    eases: list[str | None],
    period_s: float | None = None,
) -> PiecewisePolynomial:
    """Keyframes whose eased segments (``eases[k]``: the segment from key k to k + 1, the last
    one of a loop back to the first key) are that ease from rest to rest (a ``hold``: key k's
    pose, then a step), and whose runs between are the method's, through their own keys, at rest
    where they meet an eased segment. A loop (``period_s``) walks its segments from an eased one
    round to it, so a run may cross the seam; the result is put back to start at the first key."""
    from motionkit.eases import shape

    n = len(times)
    loop = period_s is not None
    count = n if loop else n - 1  # segments
    first = next(k for k, e in enumerate(eases) if e is not None) if loop else 0

    def at(k: int) -> float:  # key k's time, unrolled
        return float(times[k % n] + (k // n) * period_s) if loop else float(times[k])  # type: ignore[operator]

    whole = None
    if method in LOCAL_EASED:  # the family's own segments; its tangents where the keys are not at rest
        whole = interpolate(times, poses, method, periodic=loop, period_s=period_s, **options)
    segments: list[_Segment] = []
    k, last = first, first + count
    while k < last:
        ease = eases[k % n]
        if ease is not None:
            h, p0, p1 = at(k + 1) - at(k), poses[k % n], poses[(k + 1) % n]
            if ease == "hold":
                segments.append((k, 0.0, h, p0[None, :]))
            else:
                s = shape(ease).time_scaled(h)
                coeffs = s.coeffs * (p1 - p0)[None, None, :]
                coeffs[0] += p0
                segments += [
                    (k, float(b - s.start_s), float(d), coeffs[:, i])
                    for i, (b, d) in enumerate(zip(s.breakpoints_s[:-1], np.diff(s.breakpoints_s), strict=True))
                ]
            k += 1
            continue
        end = k
        while end < last and eases[end % n] is None:
            end += 1
        keys = np.arange(k, end + 1)
        at_rest = (loop or k > 0, loop or end < last)  # a run's end that meets an eased segment is at rest there
        if whole is not None:
            segments += _local_run(whole, keys % n, poses, options, at_rest)
        else:
            run_times = np.array([at(int(i)) for i in keys])
            curve = _run(run_times, poses[keys % n], method, options, keys % n, at_rest)
            segments += [
                (int(i), 0.0, float(d), curve.coeffs[:, j])
                for j, (i, d) in enumerate(zip(keys[:-1], np.diff(run_times), strict=True))
            ]
        k = end
    return _assembled(segments, times, period_s)


def _assembled(segments: list[_Segment], times: FloatArray, period_s: float | None) -> PiecewisePolynomial:
    """The segments as one curve from the first key, each at its key's own time (a loop's, taken
    round from where its walk began, at the key's time in the first period)."""
    n = len(times)
    size = max(c.shape[0] for *_, c in segments)
    placed = sorted(segments, key=lambda segment: (segment[0] % n, segment[1]))
    starts = [float(times[k % n]) + offset for k, offset, _, _ in placed]
    end = float(times[0] + period_s) if period_s is not None else float(times[-1])
    coeffs = np.zeros((size, len(placed), placed[0][3].shape[1]))
    for j, (*_, c) in enumerate(placed):
        coeffs[: c.shape[0], j] = c
    return PiecewisePolynomial(np.array([*starts, end]), coeffs, periodic=period_s is not None)


def _local_run(
    whole: PiecewisePolynomial,
    keys: Any,
    poses: FloatArray,
    options: Mapping[str, Any],
    at_rest: tuple[bool, bool],
) -> list[_Segment]:
    """A run of a local cubic family: its own segments between the run's keys, the first begun
    and the last ended at rest where ``at_rest`` says (a cubic Hermite segment rebuilt with that
    end's velocity 0; given Bezier handles must sit on the key there)."""
    out: list[_Segment] = []
    for j in range(len(keys) - 1):
        index = int(keys[j])
        c = np.array(whole.coeffs[:, index])
        h = float(whole.breakpoints_s[index + 1] - whole.breakpoints_s[index])
        p0, p1 = poses[int(keys[j])], poses[int(keys[j + 1])]
        v0 = c[1]
        v1 = sum(k * c[k] * h ** (k - 1) for k in range(1, c.shape[0]))
        ends = [(0, j == 0 and at_rest[0]), (1, j == len(keys) - 2 and at_rest[1])]
        if any(rest for _, rest in ends):
            for end, rest in ends:
                if not rest:
                    continue
                velocity = v0 if end == 0 else v1
                if "handles_rad" in options and np.any(np.abs(velocity) > 1e-9):
                    key = int(keys[j]) if end == 0 else int(keys[j + 1])
                    what = "handle_out_deg" if end == 0 else "handle_in_deg"
                    raise InputError(
                        f"keyframe {key}: {what} must be its pose where an eased segment begins or ends "
                        "(it is at rest there)"
                    )
                if end == 0:
                    v0 = np.zeros_like(v0)
                else:
                    v1 = np.zeros_like(v1)
            c = np.array([p0, v0, (3 * (p1 - p0) / h - 2 * v0 - v1) / h, (2 * (p0 - p1) / h + v0 + v1) / h**2])
        out.append((index, 0.0, h, c))
    return out


def _run(
    times: FloatArray,
    poses: FloatArray,
    method: str,
    options: Mapping[str, Any],
    keys: Any,
    at_rest: tuple[bool, bool],
) -> PiecewisePolynomial:
    """The method's curve through a run of keys (``keys``: their indices in the file), at rest
    at the ends ``at_rest`` says."""
    if method == "linear":
        return interpolate(times, poses, method)
    if method in ("hermite", "quintic"):
        own = interpolate(times, poses, "quintic") if method == "quintic" else None
        velocities = options.get("velocities_rad_s")
        v = np.array(velocities[keys]) if velocities is not None else own(times, 1)  # type: ignore[misc]
        picked: dict[str, Any] = {"velocities_rad_s": v}
        if method == "quintic":
            accelerations = options.get("accelerations_rad_s2")
            picked["accelerations_rad_s2"] = (
                np.array(accelerations[keys]) if accelerations is not None else own(times, 2)  # type: ignore[misc]
            )
        for end, rest in zip((0, -1), at_rest, strict=True):
            if rest:
                for key in picked:
                    given = options.get(key)
                    if given is not None and np.any(np.asarray(given[keys])[end] != 0.0):
                        number = int(keys[end])
                        what = "velocity_deg_s" if key == "velocities_rad_s" else "acceleration_deg_s2"
                        raise InputError(
                            f"keyframe {number}: {what} must be 0 where an eased segment begins or ends "
                            "(it starts and ends at rest)"
                        )
                    picked[key][end] = 0.0
        return interpolate(times, poses, method, **picked)
    # a cubic: clamped at rest where it meets an eased segment; elsewhere the end velocity the
    # method's own curve through the run has (or the clamped method's own end velocities)
    own = interpolate(times, poses, method, **options) if method != "clamped" else None
    ends = []
    for index, (end, rest) in enumerate(zip((times[0], times[-1]), at_rest, strict=True)):
        if rest:
            ends.append(np.zeros(poses.shape[1]))
        elif own is not None:
            ends.append(own(end, 1)[0])
        else:
            given = options.get("end_velocities_rad_s")
            ends.append(np.zeros(poses.shape[1]) if given is None else np.asarray(given[index]))
    return interpolate(times, poses, "clamped", end_velocities_rad_s=(ends[0], ends[1]))


def resolve_robot(motion: Section, path: Path) -> Robot:
    """The robot file a motion names (relative to the motion file), loaded; ProfileError if missing."""
    robot_path = beside(path, motion.string("robot"))
    if not os.path.lexists(robot_path):  # a loop of links exists, and reading it says so
        motion.fail(f"robot file {motion.string('robot')!r} not found (looked for {robot_path})")
    return load_robot(robot_path)


def load_keyframe_motion(path: Path, top: Section) -> Motion:
    """A keyframe motion from an already parsed file."""
    motion = Section(top.raw("motion"), str(path), "[motion]", MOTION_KEYS)
    name = motion.string("name")
    robot = resolve_robot(motion, path)
    method = motion.string("method", "natural")
    if method not in METHODS:
        motion.fail(f"unknown method {method!r}{suggest(method, METHODS)}; valid methods: {', '.join(METHODS)}")
    _check_options(motion, {k: v for k, v in motion.data.items() if k in MOTION_OPTIONS}, MOTION_OPTIONS, method)
    loop = motion.boolean("loop", False)
    period = motion.optional_positive("period_s")
    if loop and period is None:
        motion.fail("a looping motion (loop = true) needs period_s")
    if not loop and period is not None:
        motion.fail("period_s is only meaningful with loop = true")
    reader = _Reader(path, robot, _joints(motion, robot))
    times, poses, sections = _keyframes(reader, top, method)
    if period is not None and not period - (times[-1] - times[0]) >= MIN_SPACING_S:
        motion.fail(
            f"period_s ({period:g}) must be longer than the time from the first to the last keyframe "
            f"({times[-1] - times[0]:g} s): the first pose comes round again after the last keyframe"
        )
    options = _method_options(reader, motion, sections, method, loop)
    eases = _eases(sections, loop)
    try:
        if eases is None:
            curve = interpolate(times, poses, method, periodic=loop, period_s=period, **options)
        else:
            curve = _eased(times, poses, method, options, eases, period)
    except InputError as err:  # keyframes the file's checks let through but the family refuses
        raise ProfileError(str(path), str(err)) from None
    timing = read_timing(top, str(path), curve, method) if top.has("timing") else None
    if timing is not None:
        curve = compose(curve, path_time(*timing, loop), loop)
    return Motion(
        name, path, robot, reader.joints, method, loop, period, times, poses, options, curve, top.data, timing
    )


def read_timing(
    top: Section, file: str, path: PiecewisePolynomial, method: str | None
) -> tuple[FloatArray, FloatArray]:
    """A ``[timing]`` table (written by ``motionkit retime``): ``t_s``, the times at which the
    path (the keyframes', or a layered file's composition: ``method`` None) reaches ``path_s``,
    its own times; both strictly increasing, ``path_s`` holding every breakpoint of the path
    (every keyframe's ``t_s``, and a loop's end, one period on)."""
    table = Section(top.raw("timing"), file, "[timing]", TIMING_KEYS)
    if method is not None and method not in PATH_METHODS:
        table.fail(f"a [timing] table retimes a path through the keyframes, which method {method!r} does not keep")
    arrays = []
    for key in TIMING_KEYS:
        values = table.raw(key)
        if not isinstance(values, list) or len(values) < 2:
            table.fail(f"{key} must be an array of at least 2 numbers")
        array = np.array([table.as_number(v, key) for v in values])
        if np.any(np.diff(array) < MIN_SPACING_S):
            k = int(np.argmax(np.diff(array) < MIN_SPACING_S)) + 1
            table.fail(f"{key}[{k}] is not {MIN_SPACING_S:g} s or more after {key}[{k - 1}]: it must increase")
        arrays.append(array)
    t, along = arrays
    if t.size != along.size:
        table.fail(f"t_s has {t.size} values and path_s {along.size}: one time for each path time")
    breakpoints = path.breakpoints_s
    missing = breakpoints[~np.isin(breakpoints, along)]
    if missing.size or along[0] != breakpoints[0] or along[-1] != breakpoints[-1]:
        what = f"{missing[0]:.9g}" if missing.size else f"{breakpoints[0]:.9g} to {breakpoints[-1]:.9g}"
        table.fail(f"path_s must run from the first keyframe's t_s to the path's end through every keyframe's ({what})")
    return t, along
