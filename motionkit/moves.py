"""The one online move generator: from any joint state to a target state, within the limits.

Every move the player makes is planned here: the approach from where the robot stands, the
blend into a motion, a goto, a retarget, the rejoin after a gap and the stop to rest. A move is
time-optimal under each joint's velocity, acceleration and jerk limits and time-synchronised
across joints (all arrive together), computed by Ruckig (community edition; Berscheid and
Kröger, "Jerk-limited Real-time Trajectory Generation with Arbitrary Target States", RSS 2021),
then converted exactly into a :class:`~motionkit.curve.PiecewisePolynomial`: with the jerk
constant on each of its phases, every phase is a cubic, so the exact limit check, the stream
and the plots apply unchanged.

Ruckig's community edition does not keep position limits, so that is done here: a move whose
exact position extremes leave a joint's range is planned again as a time-optimal stop to rest
followed by a move from rest (which never overshoots its target); a state that cannot stop
before a limit, or a target outside the limits, is refused with a :class:`LimitError` naming
the joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from ruckig import (
    ControlInterface,
    InputParameter,
    Result,
    Ruckig,
    RuckigError,
    Synchronization,
    Trajectory,
)

from motionkit.curve import FloatArray, PiecewisePolynomial, join
from motionkit.errors import InputError, LimitError
from motionkit.limits import JointLimits, expect_limits
from motionkit.numbers import real

# A robot.toml without jerk limits still gets jerk-limited moves (so acceleration is continuous,
# also across a retarget): each joint may go from no acceleration to its limit in this long.
DEFAULT_JERK_TIME_S = 0.05
_JERK_TIME_RANGE_S = (1e-4, 1e2)
# Ruckig is given limits this much (relative) inside ours, so its rounding never reaches them.
_MARGIN = 1e-7
_NUDGE = 1e-6  # and this much further inside where its calculation fails on a profile boundary
# Two states this close (rad, rad/s, rad/s^2) are the same: there is nothing to move.
_SAME = 1e-12
# Two states closer than this in position (rad), velocity (rad/s) and acceleration (rad/s^2) are
# the same for a move: a long run's rounding leaves such differences (1e-15 rad/s, 5e-12 rad/s^2),
# and Ruckig can fail to synchronise a move that small. An encoder tick is about 1.5e-3 rad.
_NEAR = np.array([1e-9, 1e-7, 1e-5])
# A velocity (rad/s) or acceleration (rad/s^2) this small is a long run's rounding, given to Ruckig
# as 0: a joint with nothing to move and 1e-15 rad/s left can be given a time-synchronised profile
# that swings a degree out and back to take as long as the others.
_RESIDUE = (1e-10, 1e-8)
# Phase boundaries of different joints closer than this (s) become one breakpoint.
_MERGE_S = 1e-13
_POSITION_SLACK = 1e-9  # rad: the exact range, to rounding
# A timed move longer than this (s) is not planned by Ruckig in one piece: its time-synchronised
# profiles round by more than 1e-9 rad beyond about 1,000 s, fail to synchronise beyond about
# 3,000 s, and are refused beyond 7,600 s (its ErrorTrajectoryDuration). It is made of three
# pieces, each exact at any length: the time-optimal stop, a rest-to-rest quintic, and the
# time-optimal start into the target (a stop from the target, played backwards).
_LONG_MOVE_S = 100.0
# The rest-to-rest quintic 10s^3 - 15s^4 + 6s^5 (s = t/T) over a distance d: its peak velocity,
# acceleration and jerk are these times d/T, d/T^2 and d/T^3.
_QUINTIC_PEAKS = (1.875, 10.0 / math.sqrt(3.0), 60.0)
_JERK_RETRIES = 3


@dataclass(frozen=True, eq=False)
class JointState:
    """Positions, velocities and accelerations of every joint, each (joints,)."""

    positions_rad: FloatArray
    velocities_rad_s: FloatArray
    accelerations_rad_s2: FloatArray

    def __post_init__(self) -> None:
        rows = [np.array(np.atleast_1d(getattr(self, f)), dtype=np.float64) for f in _FIELDS]
        if len({r.shape for r in rows}) != 1 or rows[0].ndim != 1:
            raise InputError(f"a JointState needs three arrays of one shape (joints,), got {[r.shape for r in rows]}")
        for name, row in zip(_FIELDS, rows, strict=True):
            if not np.all(np.isfinite(row)):
                raise InputError(f"{name} must be finite, got {row.tolist()}")
            row.setflags(write=False)
            object.__setattr__(self, name, row)

    @classmethod
    def at_rest(cls, positions_rad: ArrayLike) -> JointState:
        """Standing still at ``positions_rad``."""
        p = np.atleast_1d(np.asarray(positions_rad, dtype=np.float64))
        return cls(p, np.zeros_like(p), np.zeros_like(p))

    @classmethod
    def of(cls, curve: PiecewisePolynomial, t_s: float) -> JointState:
        """The state of ``curve`` at ``t_s``."""
        p, v, a = curve.evaluate([t_s])[:, 0, :]
        return cls(p, v, a)

    @classmethod
    def from_array(cls, state: ArrayLike) -> JointState:
        """From a (3, joints) array of rows p, v, a."""
        p, v, a = np.asarray(state, dtype=np.float64)
        return cls(p, v, a)

    @property
    def joints(self) -> int:
        """Number of joints."""
        return int(self.positions_rad.size)

    @property
    def is_at_rest(self) -> bool:
        """No velocity and no acceleration left (to rounding)."""
        return at_rest(self.as_array())

    def as_array(self) -> FloatArray:
        """(3, joints): rows p, v, a."""
        return np.stack([self.positions_rad, self.velocities_rad_s, self.accelerations_rad_s2])

    def same_as(self, other: JointState) -> bool:
        """Whether ``other`` is this state to within rounding (positions, velocities and accelerations)."""
        return bool(np.abs(self.as_array() - other.as_array()).max() <= _SAME)

    def near(self, other: JointState) -> bool:
        """Whether ``other`` differs from this state by no more than a long run's rounding
        (``_NEAR``: far below a servo's resolution): nothing there for a move to do."""
        difference = np.abs(self.as_array() - other.as_array()).max(axis=1)
        return bool(np.all(difference <= _NEAR))


_FIELDS = ("positions_rad", "velocities_rad_s", "accelerations_rad_s2")


def at_rest(state: FloatArray) -> bool:
    """A (3, joints) state (rows p, v, a) with no velocity and no acceleration left (to rounding)."""
    return bool(np.abs(state[1:]).max() <= 1e-9)


def _phases(profiles: list[Any]) -> tuple[list[int], list[list[float]]]:
    """Every joint's phases (its brake first, if any), laid end to end: the count per joint,
    and five lists: durations, and p, v, a and jerk at each phase's start."""
    counts: list[int] = []
    fields: list[list[float]] = [[], [], [], [], []]
    t, p, v, a, j = fields
    for profile in profiles:
        brake = profile.brake
        parts = [brake, profile] if brake.duration > 0 else [profile]
        count = 0
        for part in parts:
            n = len(part.t)
            t += part.t
            p += part.p[:n]
            v += part.v[:n]
            a += part.a[:n]
            j += part.j
            count += n
        counts.append(count)
    return counts, fields


def _rounding_off(values: FloatArray, residue: float) -> FloatArray:
    """``values`` with those within ``residue`` of 0 made 0."""
    return np.where(np.abs(values) <= residue, 0.0, values)


def _jerk_for(acceleration: FloatArray, room_rad_s: FloatArray, where: Any) -> FloatArray:
    """The jerk (a margin over it) that takes ``acceleration`` to 0 within a velocity change of
    ``room_rad_s``, where ``where``; 0 elsewhere."""
    with np.errstate(divide="ignore", invalid="ignore"):
        needed: FloatArray = np.where(
            where, 1.25 * acceleration * acceleration / (2 * np.maximum(room_rad_s, 1e-12)), 0.0
        )
    return needed


def to_curve(trajectory: Trajectory, end: JointState) -> PiecewisePolynomial:
    """Ruckig's trajectory as one cubic PiecewisePolynomial on the union of every joint's
    phase boundaries; after its own profile ends, a joint is in ``end``'s state."""
    duration = float(trajectory.duration)
    counts_list, fields = _phases(trajectory.profiles[0])
    joints, counts = len(counts_list), np.array(counts_list)
    width = int(counts.max()) + 1  # and the state at the end, held
    # every joint's phases in one table (5, joints, width), padded with the end state (jerk 0)
    table = np.zeros((5, joints, width))
    table[1:4] = end.as_array()[:, :, None]
    row = np.repeat(np.arange(joints), counts)
    column = np.arange(row.size) - np.repeat(np.cumsum(counts) - counts, counts)
    table[:, row, column] = np.array(fields)
    durations, p, v, a, j = table
    starts = np.concatenate([np.zeros((joints, 1)), np.cumsum(durations[:, :-1], axis=1)], axis=1)
    edges = np.sort(starts[(starts > _MERGE_S) & (starts < duration - _MERGE_S)])
    keep = np.concatenate([[True], np.diff(edges) > _MERGE_S]) if edges.size else np.zeros(0, dtype=bool)
    breaks = np.concatenate([[0.0], edges[keep], [duration]])
    u0 = breaks[:-1]
    # each segment's phase, per joint: the one its middle is in (a phase shorter than _MERGE_S
    # has no segment of its own, and its neighbour takes its sliver); one search over every
    # joint's rows laid end to end, each shifted past the one before
    shift = (duration + 1.0) * np.arange(joints)[:, None]
    flat = (starts + shift).ravel()
    middle = 0.5 * (breaks[:-1] + breaks[1:])
    found = np.searchsorted(flat, (middle[None, :] + shift).ravel(), side="right") - 1
    phase = found.reshape(joints, -1) - width * np.arange(joints)[:, None]  # (joints, segments)
    dof = np.arange(joints)[:, None]
    dt = u0[None, :] - starts[dof, phase]
    p, v, a, j = p[dof, phase], v[dof, phase], a[dof, phase], j[dof, phase]
    coeffs = np.stack(
        [
            p + dt * (v + dt * (a / 2 + dt * j / 6)),
            v + dt * (a + dt * j / 2),
            (a + dt * j) / 2,
            j / 6,
        ]
    ).transpose(0, 2, 1)  # (4, segments, joints)
    return PiecewisePolynomial(breaks, coeffs)


def cubic_position_range(curve: PiecewisePolynomial) -> tuple[FloatArray, FloatArray]:
    """Exact lowest and highest position per joint of a cubic curve, (joints,) each: at the
    segments' ends and where the velocity (a quadratic) has a root inside a segment."""
    c0, c1, c2, c3 = curve.coeffs
    h = np.diff(curve.breakpoints_s)[:, None]
    disc = c2 * c2 - 3.0 * c1 * c3  # of 3 c3 u^2 + 2 c2 u + c1, over 4
    root = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        # the numerically stable pair of roots, and the linear case where c3 vanishes
        q = -(c2 + np.copysign(root, c2))
        roots = [q / (3.0 * c3), c1 / q, -c1 / (2.0 * c2)]
    low = np.minimum(c0, c0 + h * (c1 + h * (c2 + h * c3)))
    high = np.maximum(c0, c0 + h * (c1 + h * (c2 + h * c3)))
    for u in roots:
        inside = np.isfinite(u) & (u > 0) & (u < h) & (disc >= 0)
        u = np.where(inside, u, 0.0)
        p = c0 + u * (c1 + u * (c2 + u * c3))
        low, high = np.minimum(low, p), np.maximum(high, p)
    return low.min(axis=0), high.max(axis=0)


class MoveGenerator:
    """Plans moves for one robot's limits; keeps Ruckig's buffers, so planning allocates little.

    Parameters
    ----------
    limits : JointLimits
        Position, velocity, acceleration and (optional) jerk limits per joint. Without jerk
        limits, each joint's jerk is its acceleration limit over ``jerk_time_s``.
    jerk_time_s : float
        See above; seconds.
    """

    def __init__(self, limits: JointLimits, jerk_time_s: float = DEFAULT_JERK_TIME_S) -> None:
        expect_limits(limits)
        jerk_time_s = real(jerk_time_s, "jerk_time_s")
        if not _JERK_TIME_RANGE_S[0] <= jerk_time_s <= _JERK_TIME_RANGE_S[1]:
            low, high = _JERK_TIME_RANGE_S
            raise InputError(f"jerk_time_s is {jerk_time_s!r}; allowed {low:g}..{high:g} s")
        self.limits = limits
        joints = limits.joints
        jerk = limits.max_jerk_rad_s3
        self.jerk_limited = jerk is not None
        self.max_jerk_rad_s3 = limits.max_acceleration_rad_s2 / jerk_time_s if jerk is None else jerk
        self._otg = Ruckig(joints)
        # Ruckig's input (the limits it is given, and the last plan's states) and its last
        # trajectory: for the benchmark, which plans beside it with the same limits
        self.ruckig_input = InputParameter(joints)
        self.ruckig_trajectory = Trajectory(joints)
        inside = 1.0 - _MARGIN
        self.ruckig_input.max_velocity = (limits.max_velocity_rad_s * inside).tolist()
        self.ruckig_input.max_acceleration = (limits.max_acceleration_rad_s2 * inside).tolist()
        self.ruckig_input.max_jerk = (self.max_jerk_rad_s3 * inside).tolist()
        self._jerk_raised = False

    # ---------------------------------------------------------------------------- public
    def move(
        self, start: JointState, target: JointState, duration_s: float | None = None
    ) -> PiecewisePolynomial | None:
        """From ``start`` to ``target`` (a state to arrive in, possibly moving), all joints
        arriving together, in the shortest time the limits allow or in ``duration_s`` if that is
        longer. None when ``start`` already is ``target``.

        Raises
        ------
        LimitError
            A target position outside a joint's limits, or a start moving towards a limit too
            fast to stop before it.
        """
        target = self._check_target(target)
        if start.same_as(target):
            return None
        if duration_s is not None and duration_s > _LONG_MOVE_S:
            long = self._long_move(start, target, duration_s)
            if long is not None:
                return long
        try:
            direct = self._plan(start, target, duration_s)
        except LimitError:
            if start.near(target):
                return None  # rounding apart: nothing to move
            raise
        if direct is None:
            return None  # the same state once rounding is off
        joint = self._outside(direct)
        if joint is None:
            return direct
        # the shortest way overshoots: stop first (time-optimal, so if even that leaves the
        # range, nothing can help), then go from rest, which never overshoots a target at rest
        brake = self.stop(start)
        if brake is not None:
            rest = JointState.at_rest(brake(brake.end_s)[0])
            left = None if duration_s is None else max(duration_s - brake.duration_s, 0.0) or None
            onward = self._plan(rest, target, left)
            if onward is None:
                return brake
            joint = self._outside(onward)
            if joint is None:
                return join([brake, onward])
        raise LimitError(
            f"no move to this target keeps joint {self._name(joint)} inside its position limits "
            f"{math.degrees(self.limits.min_rad[joint]):.1f}..{math.degrees(self.limits.max_rad[joint]):.1f} deg"
        )

    def stop(self, start: JointState) -> PiecewisePolynomial | None:
        """The shortest stop to rest from ``start``, each joint on its own (each comes to rest
        as soon as it can and stays there). None when ``start`` is at rest already.

        Raises
        ------
        LimitError
            A joint moving towards one of its limits too fast to stop before it.
        """
        if start.is_at_rest:
            return None
        self._load(start)
        inp = self.ruckig_input
        inp.control_interface = ControlInterface.Velocity
        inp.synchronization = Synchronization.No
        zeros = [0.0] * start.joints
        inp.target_velocity, inp.target_acceleration = zeros, zeros
        inp.minimum_duration = None
        # without jerk limits the jerk is ours: a curve may have turned harder than the default
        # allows, so a stop that overshoots is tried again with more (each time four times more)
        j = 0
        for attempt in range(1 if self.jerk_limited else _JERK_RETRIES + 1):
            if attempt:
                self.ruckig_input.max_jerk = [4.0 * j for j in self.ruckig_input.max_jerk]
                self._jerk_raised = True
            self._calculate("stop")
            if self.ruckig_trajectory.duration <= _MERGE_S:
                return None  # at rest once rounding is off
            end = self.ruckig_trajectory.at_time(self.ruckig_trajectory.duration)[0]
            curve = to_curve(self.ruckig_trajectory, JointState.at_rest(end))
            outside = self._outside(curve)
            if outside is None:
                return curve
            j = outside
        raise LimitError(
            f"joint {self._name(j)} moves at {math.degrees(start.velocities_rad_s[j]):.1f} deg/s towards its "
            "limit, too fast to stop before it"
        )

    # --------------------------------------------------------------------------- private
    def _long_move(self, start: JointState, target: JointState, duration_s: float) -> PiecewisePolynomial | None:
        """A timed move longer than ``_LONG_MOVE_S``: stop, glide at rest-to-rest, start into
        ``target``; None where the stop and the start leave less than half the time, or the
        glide would break a limit (Ruckig plans it then, as any move)."""
        brake = self.stop(start)
        backwards = JointState(target.positions_rad, -target.velocities_rad_s, target.accelerations_rad_s2)
        try:
            arrival = self.stop(backwards)
        except LimitError:
            return None  # no way into the target from rest within the limits: Ruckig says why
        arrival = None if arrival is None else arrival.reversed()
        here = start.positions_rad if brake is None else brake(brake.end_s)[0]
        there = target.positions_rad if arrival is None else arrival(arrival.start_s)[0]
        glide_s = duration_s - sum(c.duration_s for c in (brake, arrival) if c is not None)
        if glide_s < duration_s / 2:
            return None
        d = there - here
        peaks = [k * np.abs(d) / glide_s ** (n + 1) for n, k in enumerate(_QUINTIC_PEAKS)]
        bounds = [self.limits.max_velocity_rad_s, self.limits.max_acceleration_rad_s2, self.max_jerk_rad_s3]
        if any(np.any(p > b * (1 - _MARGIN)) for p, b in zip(peaks, bounds, strict=True)):
            return None
        coeffs = np.zeros((6, 1, d.size))
        coeffs[0, 0] = here
        coeffs[3:, 0] = np.outer([10.0, -15.0, 6.0], d) / glide_s ** np.arange(3, 6)[:, None]
        glide = PiecewisePolynomial(np.array([0.0, glide_s]), coeffs)
        return join([c for c in (brake, glide, arrival) if c is not None])

    def _load(self, start: JointState, target: JointState | None = None) -> None:
        if start.joints != self.limits.joints:
            raise InputError(f"the state has {start.joints} joints, the limits {self.limits.joints}")
        self.ruckig_input.current_position = start.positions_rad.tolist()
        self.ruckig_input.current_velocity = _rounding_off(start.velocities_rad_s, _RESIDUE[0]).tolist()
        self.ruckig_input.current_acceleration = _rounding_off(start.accelerations_rad_s2, _RESIDUE[1]).tolist()
        if not self.jerk_limited:
            self._fit_jerk(start, target)

    def _fit_jerk(self, start: JointState, target: JointState | None = None) -> None:
        """Without jerk limits the jerk is ours to choose: a state accelerating towards its
        velocity limit (a proven curve may, with more jerk than the default) gets enough jerk to
        take its acceleration away before the velocity limit is reached; and a target arrived in
        with an acceleration that came away from the velocity limit, enough to have put it there."""
        room_v = self.limits.max_velocity_rad_s * (1 - 10 * _MARGIN)
        v, a = start.velocities_rad_s, start.accelerations_rad_s2
        needed = _jerk_for(a, room_v - np.abs(v), (v * a > 0) & (a != 0))
        if target is not None:
            vf, af = target.velocities_rad_s, target.accelerations_rad_s2
            needed = np.maximum(needed, _jerk_for(af, room_v - np.where(af < 0, vf, -vf), af != 0))
        if np.any(needed > self.max_jerk_rad_s3):
            self.ruckig_input.max_jerk = (np.maximum(needed, self.max_jerk_rad_s3) * (1 - _MARGIN)).tolist()
            self._jerk_raised = True
        elif self._jerk_raised:
            self.ruckig_input.max_jerk = (self.max_jerk_rad_s3 * (1 - _MARGIN)).tolist()
            self._jerk_raised = False

    def _aim(self, target: JointState) -> tuple[list[float], list[float]]:
        """The target's velocity and acceleration as Ruckig takes them (it refuses a target
        on or past the limits it is given, or one that the velocity limit would have had to be
        crossed to arrive in): inside those limits by their own margin, the acceleration eased
        where it would need more jerk than there is. A proven curve may be on its limits, and a
        state on a limit is a state like any other (DESIGN.md, invariant 11); what changes is
        far below a servo's resolution, or an acceleration the move arrives at a little lower."""
        inside = 1 - 2 * _MARGIN
        v_max = self.limits.max_velocity_rad_s * inside
        a_max = self.limits.max_acceleration_rad_s2 * inside
        jerk = np.asarray(self.ruckig_input.max_jerk, dtype=np.float64) * (1 - _MARGIN)
        v = np.clip(_rounding_off(target.velocities_rad_s, _RESIDUE[0]), -v_max, v_max)
        a = np.clip(_rounding_off(target.accelerations_rad_s2, _RESIDUE[1]), -a_max, a_max)
        room = np.maximum(v_max - np.where(a < 0, v, -v), 0.0)
        a = np.copysign(np.minimum(np.abs(a), np.sqrt(2.0 * jerk * room)), a)
        return v.tolist(), a.tolist()

    def _plan(self, start: JointState, target: JointState, duration_s: float | None) -> PiecewisePolynomial | None:
        self._load(start, target)
        inp = self.ruckig_input
        inp.control_interface = ControlInterface.Position
        inp.synchronization = Synchronization.Time
        inp.target_position = target.positions_rad.tolist()
        inp.target_velocity, inp.target_acceleration = self._aim(target)
        inp.minimum_duration = duration_s
        self._calculate("move")
        if self.ruckig_trajectory.duration <= _MERGE_S:
            return None  # nothing to move once rounding is off
        return to_curve(self.ruckig_trajectory, target)

    def _calculate(self, what: str) -> None:
        try:
            try:
                result = self._otg.calculate(self.ruckig_input, self.ruckig_trajectory)
            except RuckigError as err:
                if "error in step" not in str(err):
                    raise
                result = self._calculate_nudged()
        except ValueError as err:  # a result its Python enum lacks: -101, longer than it plans
            raise LimitError(
                f"no {what} within the limits from this state: it would take longer than the 7,600 s "
                f"the move generator plans (its result {str(err).split()[0]})"
            ) from None
        except RuckigError as err:  # a state Ruckig refuses outright, e.g. beyond a velocity limit
            reason = " ".join(str(err).replace("[ruckig]", "").split(" input:")[0].split())  # not its input dump
            raise LimitError(f"no {what} within the limits from this state: {reason}") from None
        if result not in (Result.Working, Result.Finished):
            raise LimitError(f"no {what} within the limits from this state (the move generator said {result.name})")

    def _calculate_nudged(self) -> Result:
        """Ruckig's calculation again with the acceleration and jerk limits it is given a
        millionth further inside: its calculation fails ("error in step 1") on some inputs at the
        boundary between two profile types (a rest-to-rest move of exactly 2 a^3 / j^2, the
        distance at which the acceleration limit is just reached: ruckig issues #90, #160), and
        moving the boundary moves the input off it. The limits are put back either way."""
        inp = self.ruckig_input
        acceleration, jerk = list(inp.max_acceleration), list(inp.max_jerk)
        inp.max_acceleration = [x * (1 - _NUDGE) for x in acceleration]
        inp.max_jerk = [x * (1 - _NUDGE) for x in jerk]
        try:
            return self._otg.calculate(inp, self.ruckig_trajectory)
        finally:
            inp.max_acceleration, inp.max_jerk = acceleration, jerk

    def _check_target(self, target: JointState) -> JointState:
        """The target, refused (LimitError) outside a joint's position or velocity limits; one
        outside by no more than rounding (a move's end evaluated, a proven curve's peak) is taken
        as on the limit."""
        limits = self.limits
        if target.joints != limits.joints:
            raise InputError(f"the target has {target.joints} joints, the limits {limits.joints}")
        p = target.positions_rad
        bad = np.flatnonzero((p < limits.min_rad - _POSITION_SLACK) | (p > limits.max_rad + _POSITION_SLACK))
        if bad.size:
            j = int(bad[0])
            raise LimitError(
                f"the target of joint {self._name(j)}, {math.degrees(p[j]):.2f} deg, is outside its limits "
                f"{math.degrees(limits.min_rad[j]):.1f}..{math.degrees(limits.max_rad[j]):.1f} deg"
            )
        fast = np.flatnonzero(np.abs(target.velocities_rad_s) > limits.max_velocity_rad_s * (1 + _MARGIN))
        if fast.size:
            j = int(fast[0])
            raise LimitError(
                f"the target velocity of joint {self._name(j)}, {math.degrees(target.velocities_rad_s[j]):.1f} deg/s, "
                "is beyond its limit"
            )
        inside = np.clip(p, limits.min_rad, limits.max_rad)
        if np.array_equal(inside, p):
            return target
        return JointState(inside, target.velocities_rad_s, target.accelerations_rad_s2)

    def _outside(self, curve: PiecewisePolynomial) -> int | None:
        """The first joint whose exact position range on ``curve`` leaves its limits, or None.
        (Computed here: Ruckig's own position extrema miss some time-synchronised profiles.)"""
        low, high = cubic_position_range(curve)
        limits = self.limits
        bad = np.flatnonzero((low < limits.min_rad - _POSITION_SLACK) | (high > limits.max_rad + _POSITION_SLACK))
        return int(bad[0]) if bad.size else None

    def _name(self, j: int) -> str:
        return (self.limits.names or ())[j]


def move(
    start: JointState, target: JointState, limits: JointLimits, duration_s: float | None = None
) -> PiecewisePolynomial | None:
    """One move with a generator made for it: see :meth:`MoveGenerator.move`."""
    return MoveGenerator(limits).move(start, target, duration_s)


def stop(start: JointState, limits: JointLimits) -> PiecewisePolynomial | None:
    """One stop with a generator made for it: see :meth:`MoveGenerator.stop`."""
    return MoveGenerator(limits).stop(start)


__all__ = [
    "DEFAULT_JERK_TIME_S",
    "JointState",
    "MoveGenerator",
    "at_rest",
    "cubic_position_range",
    "move",
    "stop",
    "to_curve",
]
