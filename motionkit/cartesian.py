"""Places and straight lines for a robot with a URDF: joint angles that put a link somewhere
(:func:`solve_place`), and a joint curve that carries a link along a straight line in space at
a Cartesian speed, within every joint limit (:func:`straight_line`).

A straight line is sampled through inverse kinematics, each sample started from the one before
(so the joints follow one branch), timed by a minimum-jerk profile whose peak is the speed asked,
and fitted with a C2 spline at rest at both ends. The fit is judged densely by forward
kinematics: where it strays more than the tolerance from the line, the samples are doubled and
it is fitted again. Then the exact limit check: a curve that breaks a joint limit is slowed
uniformly until it passes (the line is the same; only its pace drops below the speed asked).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from motionkit.curve import FloatArray, JointCurve
from motionkit.errors import InputError, LimitError
from motionkit.families import interpolate
from motionkit.kinematics import Description, Target, inverse, link_frames, load_urdf, rpy_matrix
from motionkit.limits import RETIME_MARGIN, JointLimits, check_limits

LINE_TOLERANCE_M = 5e-4  # a straight line is kept within half a millimetre
_SAMPLE_SPACING_M = 5e-3  # the first sampling of a line: every 5 mm (16 samples at least)
_MOST_SAMPLES = 4097
_INSET_RAD = math.radians(0.5)
_DENSE = 16  # forward kinematics judged this many times a segment of the fitted curve


def description_of(robot: Any) -> Description:
    """A robot's URDF (its robot.toml's ``urdf``), parsed; InputError where it names none."""
    if robot.urdf is None:
        raise InputError(
            f'{robot.path}: the robot has no urdf = "..." in [robot]: places and lines are solved on its URDF '
            "(motionkit import urdf writes a robot.toml that has one)"
        )
    return load_urdf(robot.urdf)


def _movable(description: Description, robot: Any, joints: Sequence[str] | None) -> list[str]:
    urdf = {j.name for j in description.movable}
    chosen = list(joints) if joints is not None else [n for n in robot.names if n in urdf]
    for name in chosen:
        if name not in robot.names:
            raise InputError(f"no joint {name!r}; the joints are {', '.join(robot.names)}")
        if name not in urdf:
            raise InputError(f"joint {name!r} does not move in the robot's URDF: it cannot be solved for")
    if not chosen:
        raise InputError("no joint of the robot moves in its URDF: nothing to solve for")
    return chosen


def target_of(
    link: str,
    xyz_m: ArrayLike | None = None,
    rpy_deg: ArrayLike | None = None,
    axis: ArrayLike | None = None,
    look_at_m: ArrayLike | None = None,
    direction: ArrayLike | None = None,
) -> Target:
    """A :class:`~motionkit.kinematics.Target` from a place in the words of the files: an orientation as
    ``rpy_deg`` (roll about x, pitch about y, yaw about z, fixed axes)."""
    rotation = None
    if rpy_deg is not None:
        angles = np.asarray(rpy_deg, dtype=np.float64)
        if angles.shape != (3,) or not np.all(np.isfinite(angles)):
            raise InputError(f"rpy_deg must be 3 finite angles, got {rpy_deg!r}")
        rotation = rpy_matrix(*np.radians(angles))
    return Target(link, xyz_m, rotation, axis, direction, look_at_m)


def solve_place(
    description: Description,
    robot: Any,
    present: Mapping[str, float],
    target: Target,
    joints: Sequence[str] | None = None,
) -> dict[str, float]:
    """The joints solved for (radians, by name; default: every joint of the robot that moves
    ``target``'s link) that meet ``target``, solved from ``present`` (by name: where the robot
    stands) within the robot's limits. InputError where the place is out of reach (by how much)."""
    chosen = _movable(description, robot, joints)
    bounds = {name: (robot.joint(name).min_rad, robot.joint(name).max_rad) for name in chosen}
    seed = {name: float(present[name]) for name in present if name in {j.name for j in description.movable}}
    result = inverse(description, target, seed, chosen, bounds)
    pose = result.pose()
    moving = _moving(description, target.link)
    return {name: float(pose[name]) for name in chosen if name in moving}


def _moving(description: Description, link: str) -> set[str]:
    """The joints on the way from the root to ``link`` (and the joints their mimics follow)."""
    return {joint.name if joint.mimic is None else joint.mimic[0] for joint in description.lineage(link)}


@dataclass(frozen=True, eq=False)
class StraightLine:
    """A straight line's joint curve (named joints, at rest at both ends), how far it strays from
    the line at most (m, by forward kinematics at ``_DENSE`` points a segment), its Cartesian peak
    speed (m/s), and the uniform slow-down the joint limits asked (1: none)."""

    motion: JointCurve
    deviation_m: float
    peak_speed_m_s: float
    slowed_by: float
    samples: int


def straight_line(
    description: Description,
    robot: Any,
    present: Mapping[str, float],
    link: str,
    xyz_m: ArrayLike,
    speed_m_s: float,
    limits: JointLimits,
    joints: Sequence[str] | None = None,
    hold_orientation: bool = False,
) -> StraightLine:
    """The joint curve that carries ``link`` from where ``present`` has it to ``xyz_m`` along a
    straight line, at ``speed_m_s`` at most (a minimum-jerk profile: at rest at both ends),
    within :data:`LINE_TOLERANCE_M` of the line and within ``limits`` (of the robot's joints,
    by name); ``hold_orientation`` keeps the link's orientation all the way too."""
    speed = float(speed_m_s)
    if not (math.isfinite(speed) and 1e-4 <= speed <= 10.0):
        raise InputError(f"speed_m_s must be within 0.0001..10 m/s, got {speed_m_s!r}")
    goal = np.asarray(xyz_m, dtype=np.float64)
    if goal.shape != (3,) or not np.all(np.isfinite(goal)) or np.abs(goal).max() > 1e3:
        raise InputError(f"xyz_m must be 3 finite coordinates (metres, within 1 km), got {xyz_m!r}")
    chosen = _movable(description, robot, joints)
    if link not in description.links:
        raise InputError(f"the URDF has no link {link!r}")
    here = link_frames(description, {n: v for n, v in present.items() if n in {j.name for j in description.movable}})
    start, turn = here[link][0, :3, 3], here[link][0, :3, :3]
    length = float(np.linalg.norm(goal - start))
    if length < 1e-6:
        raise InputError(f"link {link!r} is at {tuple(np.round(goal * 1e3, 1))} mm already: no line to move along")
    duration = 1.875 * length / speed  # the minimum-jerk profile's peak speed is 1.875 x the mean
    count = max(16, math.ceil(length / _SAMPLE_SPACING_M))
    # inside the ranges by a little: a spline through samples that rest on a bound swings past it
    bounds = {}
    for name in chosen:
        joint = robot.joint(name)
        inset = min(_INSET_RAD, 0.01 * (joint.max_rad - joint.min_rad))
        bounds[name] = (joint.min_rad + inset, joint.max_rad - inset)
    while True:
        u = np.linspace(0.0, 1.0, count + 1)
        along = u**3 * (10 - 15 * u + 6 * u**2)  # minimum jerk, rest to rest
        points = start + along[:, None] * (goal - start)
        seed = dict(present)
        rows = []
        for k, point in enumerate(points):
            target = Target(link, point, turn if hold_orientation else None)
            try:
                solved = inverse(description, target, seed, chosen, bounds).pose()
            except InputError as err:
                raise InputError(
                    f"the line from {_mm(start)} to {_mm(goal)} leaves the reach of link {link!r} "
                    f"{length * along[k] * 1e3:.1f} mm along: {err}"
                ) from None
            seed = {**seed, **solved}
            rows.append([solved[name] for name in chosen])
        times = u * duration
        poses = np.array(rows)
        zero = np.zeros(len(chosen))
        curve = interpolate(times, poses, "clamped", end_velocities_rad_s=(zero, zero))
        deviation, peak = _deviation(description, curve, chosen, present, link, start, goal)
        if deviation <= LINE_TOLERANCE_M or count * 2 + 1 > _MOST_SAMPLES:
            break
        count *= 2
    if deviation > LINE_TOLERANCE_M:
        raise LimitError(
            f"link {link!r} strays {deviation * 1e3:.2f} mm from the straight line even with {count + 1} samples "
            "(it passes close to a singular pose): no straight line within 0.5 mm"
        )
    own = limits.select(tuple(chosen))
    report = check_limits(curve, own)
    slowed = 1.0
    for _ in range(4):
        if report.ok:
            break
        if any(v.quantity == "position" for v in report.violations):
            raise LimitError(f"the straight line leaves a joint's range: {report.violations[0]}")
        slowed *= report.stretch(own) * (1 + RETIME_MARGIN)
        curve = interpolate(times * slowed, poses, "clamped", end_velocities_rad_s=(zero, zero))
        report = check_limits(curve, own)
    if not report.ok:
        raise LimitError(f"the straight line breaks a limit however slow: {report.violations[0]}")
    return StraightLine(JointCurve(curve, tuple(chosen)), deviation, peak / slowed, slowed, count + 1)


def _mm(point: FloatArray) -> str:
    return "(" + ", ".join(f"{v * 1e3:.1f}" for v in point) + ") mm"


def _deviation(
    description: Description,
    curve: Any,
    joints: Sequence[str],
    present: Mapping[str, float],
    link: str,
    start: FloatArray,
    goal: FloatArray,
) -> tuple[float, float]:
    """The farthest the link strays from the segment start-goal along ``curve``, by forward
    kinematics at :data:`_DENSE` points a segment, and its peak speed there (finite differences)."""
    b = curve.breakpoints_s
    t = np.concatenate([(b[:-1, None] + np.diff(b)[:, None] * np.arange(_DENSE) / _DENSE).ravel(), b[-1:]])
    q = curve(t)
    positions = {n: np.full(t.size, v) for n, v in present.items() if n in {j.name for j in description.movable}}
    positions.update({name: q[:, j] for j, name in enumerate(joints)})
    x = link_frames(description, positions)[link][:, :3, 3]
    line = goal - start
    along = np.clip((x - start) @ line / float(line @ line), 0.0, 1.0)
    speed = np.linalg.norm(np.diff(x, axis=0), axis=1) / np.diff(t)
    return float(np.linalg.norm(x - (start + along[:, None] * line), axis=1).max()), float(speed.max())


__all__ = ["LINE_TOLERANCE_M", "StraightLine", "description_of", "solve_place", "straight_line", "target_of"]
