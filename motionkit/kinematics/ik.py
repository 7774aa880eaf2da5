"""Inverse kinematics on a robot's URDF: joint angles that put links where they are asked.

A target asks one link's frame for its origin at a point, for its rotation, or for one of its
axes to point along a direction or at a point (a head looking at something). The solver is
damped least squares with Levenberg-Marquardt's adaptive damping (Wampler 1986, "Manipulator
inverse kinematic solutions based on vector formulations and damped least-squares methods";
Buss 2004, "Introduction to inverse kinematics with Jacobian transpose, pseudoinverse and damped
least squares methods"), on the analytic Jacobian of the frames :func:`motionkit.kinematics.link_frames`
places, for a whole batch of targets at once.

The joint limits are constraints of every step, not a clip of the answer: a step that would
carry a joint past a bound is solved again with that joint held at it (an active set), so each
iterate stays inside. A batch member that does not converge from its seed starts again from
random seeds inside the bounds (drawn from a generator seeded by the member's own targets and
seed: the same call gives the same answer, and a member of a batch the answer it gets alone).
"""

from __future__ import annotations

import hashlib
import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionkit.errors import InputError
from motionkit.kinematics.urdf import Description, UrdfJoint

FloatArray = NDArray[np.float64]
_EYE = np.eye(4)[None]  # the root's frame, for a batch of any size

POSITION_TOLERANCE_M = 1e-5  # a hundredth of a millimetre
ANGLE_TOLERANCE_RAD = 1e-4  # 0.006 deg
ORIENTATION_WEIGHT_M = 0.1  # metres a radian of orientation error counts as, beside positions
_ITERATIONS = 300  # per start
_RESTARTS = 8  # rounds of restarts, each of _FAN starts a member
_FAN = 8
_NEAR = (0.1, 0.3, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)  # the first restarts' spreads about the seed (1: anywhere)
_AGAIN = 3  # rounds that end no closer than the best, before a member is given up
_DAMPING = (1e-9, 1e-1, 1e4)  # least, first, most (LM's lambda squared, in the units of J^T J)
_CONTINUOUS_SPAN = math.pi  # where a continuous joint's random restarts are drawn
_STALLED = 1e-12  # a step this small (radians) changes nothing: a local minimum


@dataclass(frozen=True)
class Target:
    """What one link is asked (root frame, metres): its frame's origin at ``xyz_m``; and
    optionally its ``rotation`` (3 x 3), or its ``axis`` (in its own frame) along ``direction``
    or toward the point ``look_at_m``. Each may be one value or a batch ((batch, 3), (batch, 3,
    3)); batches of the targets of one call are the same length."""

    link: str
    xyz_m: ArrayLike | None = None
    rotation: ArrayLike | None = None
    axis: ArrayLike | None = None
    direction: ArrayLike | None = None
    look_at_m: ArrayLike | None = None


@dataclass(frozen=True, eq=False)
class IKResult:
    """The solution: ``positions_rad`` (batch, joints) in the order of ``joints``; per batch
    member and target, the distance left to the asked point (m) and the angle left to the asked
    orientation or direction (rad; 0 where none was asked); ``converged`` per batch member
    (every target within the tolerances); ``starts`` how many starts the slowest member took."""

    joints: tuple[str, ...]
    positions_rad: FloatArray
    position_error_m: FloatArray
    angle_error_rad: FloatArray
    converged: NDArray[np.bool_]
    starts: int
    held: Mapping[str, float] = field(default_factory=dict)  # joints not solved for, where they stood

    def pose(self, index: int = 0) -> dict[str, float]:
        """Batch member ``index`` as joint name -> radians (the held joints too)."""
        return {**self.held, **dict(zip(self.joints, self.positions_rad[index].tolist(), strict=True))}


@dataclass(frozen=True)
class _Asked:
    """A target as arrays of the batch: the link, and each of its asks (None where not asked)."""

    link: str
    xyz: FloatArray | None
    rotation: FloatArray | None
    axis: FloatArray | None
    direction: FloatArray | None
    point: FloatArray | None


def _batch(value: ArrayLike | None, shape: tuple[int, ...], what: str) -> FloatArray | None:
    if value is None:
        return None
    array = np.asarray(value, dtype=np.float64)
    if array.shape == shape:
        array = array[None]
    if array.ndim != len(shape) + 1 or array.shape[1:] != shape:
        raise InputError(f"{what} must have shape {shape} or (batch, {', '.join(map(str, shape))}), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InputError(f"{what} must be finite")
    if np.abs(array).max(initial=0.0) > 1e6:
        raise InputError(f"{what} holds a value beyond 1e6")
    return array


def _unit(array: FloatArray | None, what: str) -> FloatArray | None:
    if array is None:
        return None
    norms = np.linalg.norm(array, axis=-1, keepdims=True)
    if np.any(norms < 1e-12):
        raise InputError(f"{what} must not be zero")
    result: FloatArray = array / norms
    return result


def _asked(target: Target, links: Sequence[str], where: str) -> _Asked:
    if target.link not in links:
        close = [name for name in links if target.link.lower() in name.lower()][:3]
        shown = ", ".join(links[:12]) + (f" and {len(links) - 12} more" if len(links) > 12 else "")
        hint = f" (did you mean {', '.join(close)}?)" if close else f" (its links: {shown})"
        raise InputError(f"{where}: the URDF has no link {target.link!r}{hint}")
    xyz = _batch(target.xyz_m, (3,), f"{where}: xyz_m")
    rotation = _batch(target.rotation, (3, 3), f"{where}: rotation")
    if rotation is not None:
        should_be_eye = np.einsum("bji,bjk->bik", rotation, rotation)
        if np.abs(should_be_eye - np.eye(3)).max() > 1e-6 or np.any(np.linalg.det(rotation) < 0):
            raise InputError(f"{where}: rotation must be a rotation matrix (orthonormal, determinant 1)")
    axis = _unit(_batch(target.axis, (3,), f"{where}: axis"), f"{where}: axis")
    direction = _unit(_batch(target.direction, (3,), f"{where}: direction"), f"{where}: direction")
    point = _batch(target.look_at_m, (3,), f"{where}: look_at_m")
    if (direction is not None or point is not None) and axis is None:
        raise InputError(f"{where}: direction and look_at_m point one of the link's axes: give axis too")
    if axis is not None and (direction is None) == (point is None):
        raise InputError(f"{where}: an axis points along a direction or at a point (look_at_m): give one of them")
    if rotation is not None and axis is not None:
        raise InputError(f"{where}: a rotation fixes every axis: give it or an axis to point, not both")
    if xyz is None and rotation is None and axis is None:
        raise InputError(f"{where}: asks nothing: give xyz_m, rotation, or an axis to point")
    return _Asked(target.link, xyz, rotation, axis, direction, point)


class _Way:
    """The joints that place some links, parents first (each with its index among the moving
    ones, -1 for a fixed joint), and the constants of their frames, stacked over the moving ones:
    each one's origin (4 x 4), the origin's rotation times the axis's cross-product matrix K and
    times K squared (the Rodrigues terms), the slide of a prismatic joint, its axis, and how its
    value follows the joints solved for (a mimic joint its master's)."""

    def __init__(self, joints: Sequence[UrdfJoint], column: Mapping[str, int]) -> None:
        moving = [joint for joint in joints if joint.kind != "fixed"]
        index = iter(range(len(moving)))
        self.rows = [(joint, -1 if joint.kind == "fixed" else next(index)) for joint in joints]
        self.moving = moving
        self.axis = np.array([joint.axis for joint in moving], dtype=float).reshape(-1, 3)
        count = len(moving)
        self.origin, self.skew, self.square, self.slide = (np.zeros((count, 4, 4)) for _ in range(4))
        self.value_of = np.zeros((len(column), count))
        self.offset = np.zeros(count)
        self.held: list[tuple[int, str, float]] = []  # (moving index, master not solved for, factor)
        for m, joint in enumerate(moving):
            x, y, z = joint.axis
            cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
            self.origin[m] = joint.origin
            if joint.kind == "prismatic":
                self.slide[m, :3, 3] = joint.origin[:3, :3] @ joint.axis
            else:
                self.skew[m, :3, :3] = joint.origin[:3, :3] @ cross
                self.square[m, :3, :3] = self.skew[m, :3, :3] @ cross
            master, factor, offset = (joint.name, 1.0, 0.0) if joint.mimic is None else joint.mimic
            self.offset[m] = offset
            if master in column:
                self.value_of[column[master], m] = factor
            else:
                self.held.append((m, master, factor))


class _Chain:
    """The solver's view of a URDF: the joints solved for, their bounds, and for each target
    link the URDF joints that move it, each with the column it belongs to and its factor (a
    mimic joint moves with its master)."""

    def __init__(
        self,
        description: Description,
        joints: Sequence[str],
        bounds: Mapping[str, tuple[float, float]] | None,
    ) -> None:
        self.description = description
        self.names = tuple(joints)
        self.column = {name: j for j, name in enumerate(self.names)}
        lower, upper = [], []
        for name in self.names:
            joint = description.joint(name)
            if joint.kind == "fixed" or joint.mimic is not None:
                raise InputError(
                    f"{description.source}: joint {name!r} does not move on its own: it cannot be solved for"
                )
            low, high = (None, None) if joint.kind == "continuous" else (joint.lower, joint.upper)
            if bounds is not None and name in bounds:
                low, high = bounds[name]
            lower.append(-math.inf if low is None else float(low))
            upper.append(math.inf if high is None else float(high))
        self.lower, self.upper = np.array(lower), np.array(upper)
        if np.any(self.lower > self.upper):
            bad = self.names[int(np.argmax(self.lower > self.upper))]
            raise InputError(f"joint {bad!r}: its lower bound is above its upper bound")
        self.order = {j.name: k for k, j in enumerate(description.joints)}
        self._maps: dict[tuple[str, ...], dict[str, tuple[FloatArray, FloatArray | None]]] = {}
        self._ways: dict[tuple[str, ...], _Way] = {}

    def way(self, links: Sequence[str]) -> _Way:
        """The joints that place ``links``, parents first, and the constants of their frames."""
        key = tuple(links)
        if key not in self._ways:
            needed = {joint.name: joint for link in links for joint in self.description.lineage(link)}
            self._ways[key] = _Way(sorted(needed.values(), key=lambda j: self.order[j.name]), self.column)
        return self._ways[key]

    def frames(
        self, links: Sequence[str], q: FloatArray, held: Mapping[str, float]
    ) -> tuple[dict[str, tuple[FloatArray, FloatArray]], FloatArray, FloatArray]:
        """Each of ``links``: its rotation (members, 3, 3) and origin (members, 3) in the root's
        frame (a batch of 1 where no joint moves it), at the joints ``q`` (members, joints) and
        ``held``; and the axes and origins of the joints that move on the way to them, in the
        root's frame (members, 3, moving): the Jacobian's columns are made of them."""
        way = self.way(links)
        value = q @ way.value_of + way.offset
        for m, master, factor in way.held:
            value[:, m] += factor * held.get(master, 0.0)
        s, c = np.sin(value)[:, :, None, None], np.cos(value)[:, :, None, None]
        # each moving joint's frame in its parent's: Rodrigues after the origin, origin (I + s K +
        # (1 - c) K^2), for a revolute joint; the origin slid along the axis for a prismatic one
        local = way.origin + s * way.skew + (1.0 - c) * way.square + value[:, :, None, None] * way.slide
        placed: dict[str, FloatArray] = {self.description.root: _EYE}
        moved = np.empty_like(local)  # each moving joint's child frame (members, moving, 4, 4)
        for joint, m in way.rows:
            parent = placed[joint.parent]
            if m < 0:
                placed[joint.child] = joint.origin[None] if parent is _EYE else parent @ joint.origin
            else:
                if parent is _EYE:
                    moved[:, m] = local[:, m]
                else:
                    np.matmul(parent, local[:, m], out=moved[:, m])
                placed[joint.child] = moved[:, m]
        # a joint's axis is the same in its child's frame as in its parent's (it turns about it)
        axes = (moved[:, :, :3, :3] @ way.axis[:, :, None])[..., 0].transpose(0, 2, 1)
        ends = moved[:, :, :3, 3].transpose(0, 2, 1)
        return {link: (placed[link][:, :3, :3], placed[link][:, :3, 3]) for link in links}, axes, ends

    def maps(self, links: Sequence[str]) -> dict[str, tuple[FloatArray, FloatArray | None]]:
        """For each of ``links``: how the moving joints on the way (in :meth:`frames`' order)
        enter its Jacobian's columns: (moving, joints) factors of the revolute ones and of the
        prismatic ones (None where none is), a mimic joint counting for its master by its multiplier."""
        key = tuple(links)
        if key not in self._maps:
            moving = self.way(links).moving
            where = {joint.name: k for k, joint in enumerate(moving)}
            result = {}
            for link in links:
                revolute, prismatic = np.zeros((len(moving), len(self.names))), np.zeros((len(moving), len(self.names)))
                for joint, column, factor in self.movers(link):
                    target = prismatic if joint.kind == "prismatic" else revolute
                    target[where[joint.name], column] += factor
                result[link] = (revolute, prismatic if prismatic.any() else None)
            self._maps[key] = result
        return self._maps[key]

    def movers(self, link: str) -> list[tuple[UrdfJoint, int, float]]:
        """The joints between the root and ``link`` that move it: (joint, column, factor)."""
        found: list[tuple[UrdfJoint, int, float]] = []
        for joint in self.description.lineage(link):
            if joint.kind != "fixed":
                master, factor = (joint.name, 1.0) if joint.mimic is None else (joint.mimic[0], joint.mimic[1])
                if master in self.column:
                    found.append((joint, self.column[master], factor))
        return found

    def random(self, rng: np.random.Generator, count: int) -> FloatArray:
        low = np.where(np.isfinite(self.lower), self.lower, -_CONTINUOUS_SPAN)
        high = np.where(np.isfinite(self.upper), self.upper, _CONTINUOUS_SPAN)
        result: FloatArray = rng.uniform(low, high, size=(count, len(self.names)))
        return result


_CHAINS: dict[tuple[int, tuple[str, ...], tuple[tuple[str, str], ...]], tuple[Description, _Chain]] = {}
_KEPT_CHAINS = 32
_CHAINS_LOCK = threading.Lock()


def _chain_of(
    description: Description, names: tuple[str, ...], bounds: Mapping[str, tuple[float, float]] | None
) -> _Chain:
    """The solver's view of ``description`` for these joints and bounds, kept from an earlier
    call where there was one (a tracker solves at 100 Hz; building it costs a tenth of a solve).
    Kept with the description itself, so the id in the key cannot be another's."""
    given = () if bounds is None else tuple(sorted((str(name), repr(pair)) for name, pair in bounds.items()))
    key = (id(description), names, given)
    kept = _CHAINS.get(key)
    if kept is not None and kept[0] is description:
        return kept[1]
    chain = _Chain(description, names, bounds)
    with _CHAINS_LOCK:  # a live robot's planning thread solves beside the script's
        while len(_CHAINS) >= _KEPT_CHAINS:
            del _CHAINS[next(iter(_CHAINS))]  # the oldest
        _CHAINS[key] = (description, chain)
    return chain


def _cross(u: FloatArray, v: FloatArray) -> FloatArray:
    """u x v over axis 1 (shapes (members, 3, ...), broadcast): np.cross costs far more."""
    u0, u1, u2 = u[:, 0], u[:, 1], u[:, 2]
    v0, v1, v2 = v[:, 0], v[:, 1], v[:, 2]
    first = u1 * v2 - u2 * v1
    result: FloatArray = np.empty((first.shape[0], 3, *first.shape[1:]))
    result[:, 0], result[:, 1], result[:, 2] = first, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0
    return result


def _pick(values: FloatArray, rows: NDArray[np.intp]) -> FloatArray:
    """A target's value for the members ``rows`` (one value: the same for all)."""
    return values[rows] if values.shape[0] > 1 else values[:1]


def _evaluate(
    chain: _Chain, asks: Sequence[_Asked], q: FloatArray, held: Mapping[str, float], rows: NDArray[np.intp]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """For the batch members ``rows`` at ``q``: the residuals (members, r), their Jacobian
    (members, r, joints), and per target the distance and the angle left."""
    links = [ask.link for ask in asks]
    frames, axes, origins = chain.frames(links, q, held)
    maps = chain.maps(links)
    members, n = q.shape
    residuals: list[FloatArray] = []
    jacobians: list[FloatArray] = []
    distance = np.zeros((members, len(asks)))
    angle = np.zeros((members, len(asks)))
    for t, ask in enumerate(asks):
        rot, x = frames[ask.link]
        revolute, prismatic = maps[ask.link]
        omega = axes @ revolute  # the angular velocity each joint gives the link (members, 3, joints)
        d_x = _cross(axes, x[:, :, None] - origins) @ revolute  # d(origin)/dq
        if prismatic is not None:
            d_x += axes @ prismatic
        if ask.xyz is not None:
            offset = x - _pick(ask.xyz, rows)
            residuals.append(offset)
            jacobians.append(d_x)
            distance[:, t] = np.sqrt(np.einsum("bi,bi->b", offset, offset))
        if ask.rotation is not None:
            goal_r = np.broadcast_to(_pick(ask.rotation, rows), rot.shape)
            # each axis less its goal: 0 only at the rotation asked (a cross product of the two
            # is 0 half a turn away too); an axis turns by the joints' angular velocity crossed with it
            f = (rot - goal_r).transpose(0, 2, 1).reshape(members, 9)
            turn = np.concatenate([_cross(omega, rot[:, :, i, None]) for i in range(3)], axis=1)
            residuals.append(ORIENTATION_WEIGHT_M * f)
            jacobians.append(ORIENTATION_WEIGHT_M * turn)
            trace = np.einsum("bji,bji->b", rot, goal_r)
            angle[:, t] = np.arccos(np.clip((trace - 1.0) / 2.0, -1.0, 1.0))
        if ask.axis is not None:
            a = np.einsum("bij,bj->bi", rot, np.broadcast_to(_pick(ask.axis, rows), (members, 3)))
            d_a = _cross(omega, a[:, :, None])
            if ask.direction is not None:
                d = np.broadcast_to(_pick(ask.direction, rows), a.shape)
                d_d = np.zeros((members, 3, n))
            else:
                assert ask.point is not None
                toward = _pick(ask.point, rows) - x
                length = np.sqrt(np.einsum("bi,bi->b", toward, toward))
                if np.any(length < 1e-9):
                    raise InputError(f"link {ask.link!r} is asked to look at its own origin")
                d = toward / length[:, None]
                projector = np.eye(3)[None] - d[:, :, None] * d[:, None, :]
                d_d = -(projector @ d_x) / length[:, None, None]
            residuals.append(ORIENTATION_WEIGHT_M * (a - d))  # 0 only when they agree (a x d is 0 pointing away too)
            jacobians.append(ORIENTATION_WEIGHT_M * (d_a - d_d))
            angle[:, t] = np.arccos(np.clip(np.einsum("bi,bi->b", a, d), -1.0, 1.0))
    if len(residuals) == 1:
        return residuals[0], jacobians[0], distance, angle
    return np.concatenate(residuals, axis=1), np.concatenate(jacobians, axis=1), distance, angle


def _done(distance: FloatArray, angle: FloatArray) -> NDArray[np.bool_]:
    met = (distance <= POSITION_TOLERANCE_M) & (angle <= ANGLE_TOLERANCE_RAD)
    result: NDArray[np.bool_] = np.all(met, axis=1)
    return result


def _within(values: FloatArray, lower: FloatArray | float, upper: FloatArray | float) -> FloatArray:
    """``values`` clipped to [lower, upper] (np.clip's own checks cost more on a few elements)."""
    result: FloatArray = np.minimum(np.maximum(values, lower), upper)
    return result


def _step(system: FloatArray, gradient: FloatArray, damping: FloatArray, free: NDArray[np.bool_] | None) -> FloatArray:
    """The damped least-squares step of each member over its free joints (members, joints;
    None: all free), from the normal equations J^T J (``system``) and J^T r (``gradient``)."""
    members, n = gradient.shape
    if free is not None:  # a held joint's row and column out, its step 0
        system = np.where(free[:, :, None] & free[:, None, :], system, 0.0)
        gradient = np.where(free, gradient, 0.0)
    damped = system.copy()
    diagonal = damped.reshape(members, n * n)[:, :: n + 1]  # a view of each member's diagonal
    # Marquardt: damping along each joint's own scale (a held joint's diagonal 1)
    diagonal += damping[:, None] * np.maximum(diagonal, 1e-12) + (0.0 if free is None else ~free)
    step = np.asarray(-np.linalg.solve(damped, gradient[:, :, None])[:, :, 0], dtype=np.float64)
    return step


def _solve(
    chain: _Chain,
    asks: Sequence[_Asked],
    seeds: FloatArray,
    held: Mapping[str, float],
    rows: NDArray[np.intp],
    fanned: bool = False,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Levenberg-Marquardt from ``seeds`` for the members ``rows``: the joints reached, and per
    target the distance and angle left. ``fanned``: rows repeat members (several starts each),
    and a member's starts all stop once one of them has met its targets."""
    q = np.clip(seeds, chain.lower, chain.upper)
    residual, jacobian, distance, angle = _evaluate(chain, asks, q, held, rows)
    cost = np.einsum("br,br->b", residual, residual)
    damping = np.full(q.shape[0], _DAMPING[1])
    active = ~_done(distance, angle)
    idle = np.zeros(q.shape[0], dtype=int)  # accepted steps in a row that helped by next to nothing
    lower, upper = chain.lower, chain.upper
    for _ in range(_ITERATIONS):
        if not active.any():
            break
        # (every member still going, as a single start mostly is: views, not copies)
        at: slice | NDArray[np.intp] = slice(None) if active.all() else np.flatnonzero(active)
        q_at, jac_at, damp_at, cost_at = q[at], jacobian[at], damping[at], cost[at]
        transposed = jac_at.transpose(0, 2, 1)
        system, gradient = transposed @ jac_at, (transposed @ residual[at][:, :, None])[:, :, 0]
        step = _step(system, gradient, damp_at, None)
        trial = q_at + step
        out = (trial < lower) | (trial > upper)
        if out.any():  # joints the step would carry past a bound: taken to it and held, the rest solved again
            free = ~out
            to_bound = np.where(out, _within(trial, lower, upper) - q_at, 0.0)
            for _ in range(q.shape[1]):
                step = _step(system, gradient, damp_at, free)
                trial = q_at + step
                more = free & ((trial < lower) | (trial > upper))
                if not more.any():
                    break
                to_bound = np.where(more, _within(trial, lower, upper) - q_at, to_bound)
                free &= ~more
            step = np.where(free, step, to_bound)
        trial = _within(q_at + step, lower, upper)
        t_res, t_jac, t_dist, t_angle = _evaluate(chain, asks, trial, held, rows[at])
        t_cost = np.einsum("br,br->b", t_res, t_res)
        better = t_cost < cost_at
        # a step that helps by next to nothing, where the targets are not met: a stationary point
        # (the closest place to a target out of reach, or a local minimum); restarts do the rest
        idle_at = np.where(better, np.where(cost_at - t_cost <= 1e-2 * cost_at, idle[at] + 1, 0), idle[at])
        idle[at] = idle_at
        keep = np.flatnonzero(better) if isinstance(at, slice) else at[better]
        q[keep], residual[keep], jacobian[keep] = trial[better], t_res[better], t_jac[better]
        distance[keep], angle[keep], cost[keep] = t_dist[better], t_angle[better], t_cost[better]
        damp_at = _within(damp_at * np.where(better, 1.0 / 3.0, 10.0), _DAMPING[0], _DAMPING[2])
        damping[at] = damp_at
        # no step helps, or none moves: a local minimum (or the target is out of reach)
        stuck = (damp_at >= _DAMPING[2]) | (np.abs(step).max(axis=1) < _STALLED) | (idle_at >= 2)
        met = _done(distance[at], angle[at])
        active[at] = ~met & ~stuck
        if fanned and met.any():
            active &= ~np.isin(rows, rows[at][met])
    return q, distance, angle


def inverse(
    description: Description,
    targets: Target | Sequence[Target],
    seed_rad: Mapping[str, float] | ArrayLike | None = None,
    joints: Sequence[str] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    strict: bool = True,
) -> IKResult:
    """Joint angles that meet every target (each a :class:`Target`), for each member of their
    batch, within the joints' bounds.

    ``joints``: those solved for (default: every joint that moves on its own; of them, only those
    on the way to a target's link ever move); the others hold where ``seed_rad`` has them (a
    mapping by joint name), or at 0. ``seed_rad``: where to start,
    by name, or an array (joints,) or (batch, joints) in the order of ``joints`` (default: 0,
    within the bounds). ``bounds``: joint name -> (lower, upper), radians (metres for a
    prismatic joint), in place of the URDF's limits. ``strict``: an InputError for a target
    that is not met (how far it is out of reach, in millimetres); else see ``converged``.
    """
    asked_targets = [targets] if isinstance(targets, Target) else list(targets)
    if not asked_targets:
        raise InputError("inverse kinematics needs at least one target")
    names = tuple(joints) if joints is not None else tuple(j.name for j in description.movable)
    if not names:
        raise InputError(f"{description.source}: no joint to solve for")
    if len(set(names)) != len(names):
        raise InputError("joints lists a joint twice")
    chain = _chain_of(description, names, bounds)
    asks = [_asked(t, description.links, f"target {k} ({t.link})") for k, t in enumerate(asked_targets)]
    sizes = {
        a.shape[0] for ask in asks for a in (ask.xyz, ask.rotation, ask.axis, ask.direction, ask.point) if a is not None
    }
    sizes.discard(1)
    if len(sizes) > 1:
        raise InputError(f"the targets' batches differ in length: {sorted(sizes)}")
    held: dict[str, float] = {}
    seeds = np.zeros((1, len(names)))
    if isinstance(seed_rad, Mapping):
        for name, value in seed_rad.items():
            description.joint(name)
            if name in chain.column:
                seeds[0, chain.column[name]] = float(value)
            else:
                held[name] = float(value)
    elif seed_rad is not None:
        given = np.asarray(seed_rad, dtype=np.float64)
        seeds = given[None] if given.ndim == 1 else given
        if seeds.ndim != 2 or seeds.shape[1] != len(names):
            raise InputError(
                f"seed_rad must have {len(names)} values a row (joints {', '.join(names)}), got {given.shape}"
            )
        if seeds.shape[0] > 1:
            sizes.add(seeds.shape[0])
    if len(sizes) > 1:
        raise InputError(f"the seeds and the targets' batches differ in length: {sorted(sizes)}")
    if not np.all(np.isfinite(seeds)):
        raise InputError("seed_rad must be finite")
    batch = sizes.pop() if sizes else 1
    rows = np.arange(batch)
    relevant = np.zeros(len(names), dtype=bool)
    for ask in asks:
        for _, column, _ in chain.movers(ask.link):
            relevant[column] = True
    if not relevant.any():
        links = ", ".join(sorted({ask.link for ask in asks}))
        raise InputError(f"none of the joints solved for ({', '.join(names)}) moves {links}")
    q, distance, angle = _solve(chain, asks, np.broadcast_to(seeds, (batch, len(names))).copy(), held, rows)
    best = (q, distance, angle)
    streams: dict[int, np.random.Generator] = {}
    starts = 1
    # a member whose starts keep ending as close as its best, and no closer, is as close as it
    # gets: the target is out of reach (or met only in a basin no start has found)
    again = np.zeros(batch, dtype=int)
    first = np.clip(np.broadcast_to(seeds, (batch, len(names))), chain.lower, chain.upper)
    for round_ in range(_RESTARTS):
        missing = np.flatnonzero(~_done(best[1], best[2]) & (again < _AGAIN))
        if not missing.size:
            break
        starts += _FAN
        # _FAN random starts a member at once (a batch costs little more than one start), in the
        # first round two of them near its seed (a solution close to where it started: the next
        # keyframe of a motion, the next goal of a tracker), the others anywhere within the bounds
        fanned = np.repeat(missing, _FAN)
        near = np.tile(_NEAR, missing.size)[:, None] if round_ == 0 else 1.0
        # (only the joints that move some target's link: the others stay where they were)
        drawn = [chain.random(_stream(streams, m, asks, first), _FAN) for m in missing.tolist()]
        anywhere = np.where(relevant, np.concatenate(drawn), first[fanned])
        tries = first[fanned] + near * (anywhere - np.where(np.isfinite(first[fanned]), first[fanned], 0.0))
        q2, d2, a2 = _solve(chain, asks, tries, held, fanned, fanned=True)
        pick = _score(d2, a2).reshape(missing.size, _FAN).argmin(axis=1) + np.arange(missing.size) * _FAN
        q2, d2, a2 = q2[pick], d2[pick], a2[pick]
        score, before = _score(d2, a2), _score(best[1][missing], best[2][missing])
        better = score < before
        take = missing[better]
        best[0][take], best[1][take], best[2][take] = q2[better], d2[better], a2[better]
        same = np.abs(score - before) <= 1e-3 * POSITION_TOLERANCE_M + 1e-6 * before
        again[missing] = np.where(better & ~same, 0, again[missing] + same)
    q, distance, angle = best
    converged = _done(distance, angle)
    if strict and not converged.all():
        k = int(np.flatnonzero(~converged)[0])
        t = int(np.argmax(np.maximum(distance[k] / POSITION_TOLERANCE_M, angle[k] / ANGLE_TOLERANCE_RAD)))
        raise InputError(_unreached(asks[t], k, batch, float(distance[k, t]), float(angle[k, t])))
    return IKResult(names, q, distance, angle, converged, starts, held)


def _stream(
    streams: dict[int, np.random.Generator], member: int, asks: Sequence[_Asked], first: FloatArray
) -> np.random.Generator:
    """Batch member ``member``'s random restarts, drawn from a generator seeded by what it asks
    and where it starts: the same call gives the same answer, and a member of a batch is solved
    as it would be alone."""
    if member not in streams:
        digest = hashlib.blake2b(digest_size=16)
        digest.update(np.ascontiguousarray(first[member]).tobytes())
        for ask in asks:
            digest.update(ask.link.encode())
            for values in (ask.xyz, ask.rotation, ask.axis, ask.direction, ask.point):
                if values is not None:
                    digest.update(np.ascontiguousarray(values[member if values.shape[0] > 1 else 0]).tobytes())
        streams[member] = np.random.default_rng(int.from_bytes(digest.digest(), "little"))
    return streams[member]


def _score(distance: FloatArray, angle: FloatArray) -> FloatArray:
    """How far a member is from meeting its targets: its worst distance and angle, as metres."""
    result: FloatArray = distance.max(axis=1) + ORIENTATION_WEIGHT_M * angle.max(axis=1)
    return result


def _unreached(ask: _Asked, member: int, batch: int, distance_m: float, angle_rad: float) -> str:
    which = f" (batch member {member})" if batch > 1 else ""
    if ask.xyz is not None and distance_m > POSITION_TOLERANCE_M:
        goal = ask.xyz[member if ask.xyz.shape[0] > 1 else 0] * 1e3
        where = f"({goal[0]:.1f}, {goal[1]:.1f}, {goal[2]:.1f}) mm"
        return (
            f"link {ask.link!r}{which}: {where} is out of reach: the closest it gets within the joints' limits "
            f"is {distance_m * 1e3:.1f} mm away"
        )
    what = "the rotation asked" if ask.rotation is not None else "pointing as asked"
    return (
        f"link {ask.link!r}{which}: {what} is out of reach: the closest it gets within the joints' limits is "
        f"{math.degrees(angle_rad):.1f} deg off"
    )


__all__ = ["ANGLE_TOLERANCE_RAD", "POSITION_TOLERANCE_M", "IKResult", "Target", "inverse"]
