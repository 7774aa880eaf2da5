"""What the player's goals follow: pieces of curve, one after another, on the loop's clock.

A piece is a move of the move generator or a motion, placed at a loop time. The timeline turns
loop time into the commanded state (position, velocity, acceleration), and every change to what
the robot does is a change to its pieces, planned from the commanded state at that moment, so
position, velocity and acceleration stay continuous: a new target replaces the pieces from now
on, a queued one is appended, a stop replaces them with a move to rest, and after a gap in the
goals (the host stalled) the robot is taken at rest where it stood and brought back onto the
timeline, which resumes later by the gap.

Each piece belongs to an ``owner`` (the id of the command that made it; 0: none), so a live
robot can tell a script when its move is done, replaced or cancelled.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import LimitError
from motionkit.families.keyframes import Keyframes
from motionkit.families.quintic import quintic_segments
from motionkit.limits import check_limits
from motionkit.moves import JointState, MoveGenerator

_REJOIN_PLANS = 8
# a motion taken up again after a gap (Timeline._slowed_start): its slowed start sampled this
# often (within 0.0015 deg of the exact slowed path on the tripod gait, and 4 ms of work in the
# cycle after the gap on its 18 joints, proof included), at least this long, and doubled this
# many times at most to keep the limits
_SLOWED_KNOT_S = 0.04
_SLOWED_SHORTEST_S = 0.1
_SLOWED_TRIES = 4
HOLD_S = 1e-3  # the span of a hold piece (a hold goes on after its end all the same)


@dataclass(frozen=True)
class Piece:
    """A curve the goals follow from loop time ``t0_s`` (its ``start_s`` then) to ``end_s``.

    A move ends in its target state and rests there after its end; a motion (``motion=True``)
    that is a loop goes on round, and may end moving (where the stop to rest takes over).
    ``timed``: a move with a duration of its own (an eased goto), whose timing a gap shifts
    later but never shortens. ``cut``: made to end early, where what replaced it begins.
    Pieces never change: an edit makes new ones.
    """

    curve: PiecewisePolynomial
    t0_s: float
    end_s: float
    motion: bool = False
    owner: int = 0
    timed: bool = False
    cut: bool = False

    def state(self, t_s: float) -> FloatArray:
        """(3, joints): p, v, a at loop time ``t_s``."""
        return self.at_local(t_s - self.t0_s)

    def at_local(self, u_s: float) -> FloatArray:
        """(3, joints): p, v, a ``u_s`` into the curve; a curve that is not a loop rests on its
        last state after its end, a loop goes on round."""
        return self.curve.state_at(self.curve.start_s + u_s)

    def end_state(self) -> JointState:
        """The state (positions, velocities, accelerations) the piece ends in."""
        return JointState.from_array(self.state(self.end_s))

    def shifted(self, delay_s: float) -> Piece:
        """The same piece, ``delay_s`` later."""
        return dataclasses.replace(self, t0_s=self.t0_s + delay_s, end_s=self.end_s + delay_s)

    @property
    def keeps_timing(self) -> bool:
        """A motion or a timed move: after a gap it is rejoined along its own curve."""
        return self.motion or self.timed


def hold(positions_rad: FloatArray, t_s: float = 0.0, owner: int = 0) -> Piece:
    """Standing still at ``positions_rad`` from loop time ``t_s`` on."""
    curve = PiecewisePolynomial(np.array([0.0, HOLD_S]), np.asarray(positions_rad, dtype=np.float64)[None, None, :])
    return Piece(curve, t_s, t_s + HOLD_S, owner=owner)


class Timeline:
    """Loop time to commanded state: the pieces the goals follow, one after another.

    Every edit replaces the list of pieces (and bumps ``version``), so another thread may plan
    on a copy (:meth:`copy`, which reads both as one) while the loop goes on: a plan made for a
    switch time ahead is taken only if the timeline is still the version it was made on.
    """

    def __init__(self, generator: MoveGenerator, start: JointState | None = None) -> None:
        self.generator = generator
        pieces = [] if start is None else [hold(start.positions_rad)]
        self._view: tuple[int, list[Piece]] = (0, pieces)  # one attribute: read whole by another thread
        self._motion_s = 0.0

    @property
    def pieces(self) -> list[Piece]:
        """The pieces, in order (a list never changed in place: edits replace it)."""
        return self._view[1]

    @property
    def version(self) -> int:
        """How many edits the timeline has had (forgetting past pieces is not one)."""
        return self._view[0]

    def replace(self, pieces: list[Piece]) -> None:
        """Follow ``pieces`` (a new version)."""
        self._view = (self._view[0] + 1, list(pieces))

    def copy(self, generator: MoveGenerator) -> Timeline:
        """A timeline of the same pieces (the same version) planned with ``generator`` (a move
        generator is not shared between threads)."""
        other = Timeline(generator)
        other._view = self._view
        return other

    # ------------------------------------------------------------------------ reading
    @property
    def end_s(self) -> float:
        """When the last piece ends, loop seconds."""
        return self.pieces[-1].end_s

    def piece(self, t_s: float) -> Piece:
        """The piece in charge at loop time ``t_s`` (the last, once every piece has ended)."""
        pieces = self.pieces
        for piece in pieces:
            if t_s < piece.end_s:
                return piece
        return pieces[-1]

    def state(self, t_s: float) -> FloatArray:
        """(3, joints): the commanded p, v, a at loop time ``t_s``."""
        return self.piece(t_s).state(t_s)

    def motion_time(self, t_s: float) -> float:
        """Time into the (first) motion at loop time ``t_s``: 0 before it begins, and where it
        was left once it is over (replaced by a stop, say)."""
        motion = next((p for p in self.pieces if p.motion), None)
        if motion is not None:
            self._motion_s = max(0.0, t_s - motion.t0_s)
        return self._motion_s

    def owners_after(self, t_s: float) -> list[int]:
        """Who has pieces still to run after loop time ``t_s``, in the order they run."""
        seen: list[int] = []
        for piece in self.pieces:
            if piece.end_s > t_s and piece.owner not in seen:
                seen.append(piece.owner)
        return seen

    def owner_at(self, t_s: float) -> int:
        """Who is in charge at loop time ``t_s``."""
        return self.piece(t_s).owner

    def target(self, t_s: float, queue: bool) -> FloatArray:
        """(joints,): where each joint is headed at loop time ``t_s``: the end of the piece in
        charge (or, ``queue``d, of the last piece), or, on a piece that never ends (a motion
        played forever), where it is. A new command holds there the joints it does not name."""
        piece = self.pieces[-1] if queue else self.piece(t_s)
        state = self.state(t_s) if math.isinf(piece.end_s) else piece.state(piece.end_s)
        positions: FloatArray = state[0]
        return positions

    # ---------------------------------------------------------------------- planning
    def moves_to(
        self,
        start: JointState,
        target: JointState,
        t_s: float,
        duration_s: float | None,
        owner: int,
    ) -> list[Piece]:
        """A move from ``start`` (at loop time ``t_s``) to ``target``; none if already there."""
        curve = self.generator.move(start, target, duration_s)
        if curve is None:
            return [hold(target.positions_rad, t_s, owner)] if target.is_at_rest else []
        return [Piece(curve, t_s, t_s + curve.duration_s, owner=owner, timed=duration_s is not None)]

    def into_motion(
        self, start: JointState, motion: PiecewisePolynomial, loops: int | None, t_s: float, owner: int
    ) -> list[Piece]:
        """A blend from ``start`` (at loop time ``t_s``) into ``motion``'s first state, then the
        motion, ``loops`` times (None: forever)."""
        pieces = self.moves_to(start, JointState.of(motion, motion.start_s), t_s, None, owner)
        lead = pieces[-1].end_s if pieces else t_s
        end = math.inf if loops is None else lead + motion.duration_s * loops
        return [*pieces, Piece(motion, lead, end, motion=True, owner=owner)]

    def start_of_next(self, t_s: float, queue: bool) -> tuple[JointState, float]:
        """Where a new command starts: from the commanded state at ``t_s``; or, ``queue``d
        behind pieces still to run, from the end of the last one (its target state)."""
        last = self.pieces[-1]
        if queue and last.end_s > t_s:
            if math.isinf(last.end_s):
                raise LimitError("the motion before it plays forever: nothing can be queued after it")
            return last.end_state(), last.end_s
        return JointState.from_array(self.state(t_s)), t_s

    def command(self, t_s: float, pieces: list[Piece], queue: bool = False) -> list[int]:
        """Follow ``pieces`` from loop time ``t_s`` on (``queue``: after the pieces still to
        run); the owners whose pieces this replaced. Before ``t_s`` the pieces are what they
        were (the one in charge then ends at ``t_s``)."""
        if queue and self.pieces[-1].end_s > t_s:
            self.replace([*self.pieces, *pieces])
            return []
        kept = self.before(t_s)
        replaced = sorted(set(self.owners_after(t_s)) - {p.owner for p in pieces} - {0})
        self.replace([*kept, *(pieces or [hold(self.state(t_s)[0], t_s)])])
        return replaced

    def before(self, t_s: float) -> list[Piece]:
        """The pieces in charge before loop time ``t_s``: those that end by then, and the one in
        charge at ``t_s`` made to end there. (By their ends, not their starts: a motion rejoined
        after a gap starts before the move that brings the servos back onto it.)"""
        kept: list[Piece] = []
        for piece in self.pieces:
            if piece.end_s <= t_s:
                kept.append(piece)
                continue
            if piece.t0_s < t_s:
                kept.append(dataclasses.replace(piece, end_s=t_s, cut=True))
            break
        return kept

    def without(self, owners: Iterable[int]) -> None:
        """Drop every piece of ``owners`` (queued moves cancelled; those after them must be
        planned again from where they now start)."""
        gone = set(owners)
        self.replace([p for p in self.pieces if p.owner not in gone] or self.pieces[-1:])

    def drop_before(self, t_s: float) -> None:
        """Forget pieces that ended before ``t_s`` (keeping the last); not an edit."""
        version, pieces = self._view
        first = 0
        while first < len(pieces) - 1 and pieces[first].end_s <= t_s:
            first += 1
        if first:
            self._view = (version, pieces[first:])

    # ---------------------------------------------------------------------------- gaps
    def rejoin(self, t_s: float, last_t_s: float, held: JointState) -> dict[int, float]:
        """After a gap: from ``held`` (at rest where the last goal was, at loop time
        ``last_t_s``) back onto the timeline, which resumes later by the gap (never skipping
        ahead). A move as fast as allowed ends where it was going; a motion or a timed move is
        rejoined along its own curve a move's length later than where it was left, so it keeps
        its timing, and the pieces after it wait as long. A piece cut short by what replaced it
        is not taken up again: the gap came before the switch, and the robot comes back onto
        the piece that replaced it, from its start (its command has taken over; the one cut
        was told it was replaced). Returns how much later each owner's pieces now end, by
        owner (0 for a move as fast as allowed that ends where it was going)."""
        pieces = list(self.pieces)
        current = self.piece(last_t_s)
        ran = pieces[: pieces.index(current)]  # what ran before the piece in charge at the last goal
        index = len(ran)
        left_at = max(0.0, last_t_s - current.t0_s)  # (one that had not begun: from its start)
        # a piece cut short marks where a plan took over; every piece up to the last such mark
        # still to come is of plans replaced before the gap came (what replaced one may be cut
        # short too, and a rejoin before put its own pieces ahead of the one it cut)
        cuts = [k for k in range(index, len(pieces) - 1) if pieces[k].cut]
        if cuts:
            index, left_at = cuts[-1] + 1, 0.0
            current = pieces[index]
        # the move back is the piece's own while it runs; once the last one has ended (its
        # owner told it arrived), nobody's
        owner = current.owner if current.end_s > last_t_s else 0
        if not current.keeps_timing:
            target = current.end_state()
            joined = self.moves_to(held, target, t_s, None, owner)
            end = joined[-1].end_s if joined else t_s
            shift = end - current.end_s
            later = [p.shifted(shift) for p in pieces[index + 1 :]]
            self.replace([*ran, *(joined or [hold(held.positions_rad, t_s, owner)]), *later])
            return {owner: 0.0} | {p.owner: shift for p in later}
        slowed = self._slowed_start(held, current, left_at)
        if slowed is not None:  # along the motion's own path from where it was left
            curve, aim = slowed
            took = curve.duration_s
            # timed: a gap in it is taken up along it in turn (it is the motion's path)
            joined = [Piece(curve, t_s, t_s + took, owner=owner, timed=True)]
        else:  # off it (layers moved the robot, or the gap came before it began): onto it
            move, aim = self._catch(held, current, left_at)
            took = 0.0 if move is None else move.duration_s
            joined = [] if move is None else [Piece(move, t_s, t_s + took, owner=owner)]
        delay = t_s + took - aim - current.t0_s
        later = [p.shifted(delay) for p in pieces[index:]]
        self.replace([*ran, *joined, *later])
        return {owner: delay} | {p.owner: delay for p in later}

    def _slowed_start(
        self, held: JointState, motion: Piece, left_at: float
    ) -> tuple[PiecewisePolynomial, float] | None:
        """The motion taken up again from rest where it was left (``held`` is its point
        ``left_at`` into it), along its own path: its pace rises from 0 to its own over D
        (``sigma' = 10u^3 - 15u^4 + 6u^5``, ``u = t/D``: at rest, without a jump in acceleration
        or jerk, at either end), so no joint, nor any point of the robot, goes faster than the
        motion itself would there, and the path is the motion's; arriving ``D/2`` further into
        it. Fitted with quintic Hermite segments (position, velocity and acceleration exact at
        knots ``_SLOWED_KNOT_S`` apart) and proven within the limits; the shortest D of a few
        that passes, or None where the held point is not the motion's or none passes (the move
        onto the motion is the fallback)."""
        point = motion.at_local(left_at)
        if not np.allclose(point[0], held.positions_rad, rtol=0.0, atol=1e-9):
            return None
        length = motion.end_s - motion.t0_s
        limits = self.generator.limits
        # a first D: the pace's own acceleration q' sigma'' (at most 1.875 |q'| / D) within a
        # quarter of each joint's, for the speeds the motion has over the next second
        curve = motion.curve

        def at(local_s: FloatArray, derivatives: tuple[int, ...] = (0, 1, 2)) -> FloatArray:
            if not curve.periodic:  # a curve that is not a loop rests on its ends
                local_s = np.clip(local_s, 0.0, curve.duration_s)
            return curve.evaluate(curve.start_s + local_s, derivatives)

        ahead = at(left_at + np.linspace(0.0, 1.0, 33), (1,))[0]
        need = 4.0 * 1.875 * np.abs(ahead).max(axis=0) / limits.max_acceleration_rad_s2
        span = max(_SLOWED_SHORTEST_S, float(need.max()))
        for _ in range(_SLOWED_TRIES):
            if left_at + 0.5 * span > length:
                return None  # it would end (or turn to its end) before its pace is its own
            knots = max(8, math.ceil(span / _SLOWED_KNOT_S))
            u = np.linspace(0.0, 1.0, knots + 1)
            pace = u**3 * (10.0 - 15.0 * u + 6.0 * u**2)  # sigma'
            turn = 30.0 * u**2 * (1.0 - u) ** 2 / span  # sigma''
            sigma = left_at + span * u**4 * (2.5 - 3.0 * u + u**2)
            q = at(sigma)  # (3, knots + 1, joints)
            velocity = q[1] * pace[:, None]
            acceleration = q[2] * (pace**2)[:, None] + q[1] * turn[:, None]
            slowed = quintic_segments(Keyframes(span * u, q[0], False), velocity, acceleration)
            if check_limits(slowed, limits).ok:
                return slowed, left_at + 0.5 * span
            span *= 2.0
        return None

    def _catch(self, held: JointState, motion: Piece, left_at: float) -> tuple[PiecewisePolynomial | None, float]:
        """A move from ``held`` onto the motion, and the motion's own time where it arrives:
        as long after ``left_at`` as the move takes (a fixed point, found in a few plans);
        where that state cannot be reached within the position limits, a later one."""
        ahead = 0.0
        length = motion.end_s - motion.t0_s  # no aim beyond it: the end state has the end's timing
        for attempt in range(_REJOIN_PLANS):
            aim = min(left_at + ahead, length)
            try:
                move = self.generator.move(held, JointState.from_array(motion.at_local(aim)))
            except LimitError:
                if aim >= length:
                    break
                ahead = max(ahead, 0.05) * 2.0  # overshoots on the way there: aim further along
                continue
            took = 0.0 if move is None else move.duration_s
            if attempt >= 2 or abs(took - ahead) <= 1e-3 or aim >= length:
                return move, aim
            ahead = took
        raise LimitError("no move back onto the motion keeps the position limits")


__all__ = ["HOLD_S", "Piece", "Timeline", "hold"]
