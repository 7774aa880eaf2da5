"""What a script's commands do to the timeline, planned ahead for a switch time (DESIGN.md,
invariant 6).

The live robot's loop never plans on its cycle: the commands that came in are planned on a
copy of the timeline, for a switch time ``switch_s`` a little ahead on the commanded trajectory
(which is known until then), in a thread of their own. The loop takes the plan at its next
cycle if the goals have not yet reached the switch time and nothing has changed the timeline
since the copy was taken; otherwise the commands are planned again for a later switch time, and
the old trajectory goes on meanwhile. Either way the commanded state is continuous at the
switch: every plan starts from the state the timeline has there.

A queue is kept as commands as well as pieces, so an edit can plan again what follows it:
cancelling a queued move plans the moves behind it from where they now start, and cancelling
the move under way stops it smoothly and plans the queue from where it comes to rest.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.eases import eased
from motionkit.errors import LimitError
from motionkit.layers import (
    AT_REST,
    LayerSum,
    LiveLayer,
    Peaks,
    contribution_peaks,
    curve_peaks,
    eased_weight,
    fade_bound,
    fade_time,
    headroom,
    joined,
    prove,
    reserved,
    timeline_peaks,
)
from motionkit.limits import JointLimits
from motionkit.messages import (
    Cancel,
    Command,
    Goto,
    LayerChange,
    LayerStart,
    Outcome,
    Pause,
    Play,
    Resume,
    Seek,
    Target,
)
from motionkit.moves import JointState, MoveGenerator
from motionkit.timeline import Piece, Timeline, hold

TARGET_OWNER = -1  # the owner of set_target's moves: nobody waits for them
Planned = Goto | Play | Target  # a command that puts pieces on the timeline


@dataclass(frozen=True)
class Ending:
    """A move that ends as a plan is taken: how, and why."""

    move_id: int
    outcome: Outcome
    message: str


@dataclass
class Plan:
    """The timeline a batch of commands makes, for the timeline ``version`` it was planned on,
    from ``switch_s`` on; what ends as it is taken; the moves it starts (with their notes) and
    those it stops (cancelled: their stop ramp is theirs); the commands of every move left on
    it, to plan them again after a later edit."""

    version: int
    switch_s: float
    pieces: list[Piece]
    endings: list[Ending] = field(default_factory=list)
    notes: dict[int, str] = field(default_factory=dict)
    cancelled: set[int] = field(default_factory=set)
    commands: dict[int, Planned] = field(default_factory=dict)
    # a layer's plan: every layer from switch_s on, made on the layers of ``layers_version``
    layers: tuple[LiveLayer, ...] | None = None
    layer_sum: LayerSum | None = None  # the layers laid out for the loop's sum, here, not in the loop
    layers_version: int = -1
    paused: Paused | None = None  # the motion paused once the plan is taken (None: none)
    generator: MoveGenerator | None = None  # a layer's plan: moves within what its layers leave


@dataclass(frozen=True)
class Paused:
    """A motion paused: its play's owner and command, its curve (every joint), how far into the
    play it paused and how long the play runs in all (inf: for ever), and the commands queued
    behind it (planned again once it goes on)."""

    owner: int
    command: Play
    motion: PiecewisePolynomial
    at_s: float
    span_s: float
    behind: tuple[Planned, ...] = ()

    def state(self, at_s: float) -> FloatArray:
        """(3, joints): the motion's state ``at_s`` into the play."""
        return Piece(self.motion, 0.0, self.span_s, motion=True).at_local(at_s)


class NotYet(LimitError):
    """No stop keeps the limits from the switch time yet (moving fast near a limit): plan
    again for a later switch time, when the proven motion has gone on."""


def held(target: FloatArray, hold_rad: FloatArray) -> FloatArray:
    """A target of every joint: ``target``'s angles, and ``hold_rad``'s where it has none (NaN)."""
    return np.where(np.isnan(target), hold_rad, target)


class Planner:
    """Plans batches of commands for one robot, with a move generator of its own (the loop's
    is not shared across threads)."""

    def __init__(self, limits: JointLimits) -> None:
        self.full = self.limits = limits  # the robot's; and what the layers leave of them
        self.names = limits.names or ()
        self.generator = MoveGenerator(limits)
        self.commands: dict[int, Planned] = {}  # of the moves on the timeline (as last taken)
        self.taken = Peaks.none(limits.joints)  # what the layers running take of the limits
        self.paused: Paused | None = None  # as last taken
        self.loop_t0 = 0.0  # the loop's clock (time.monotonic) at loop time 0: for a play's start_mono_s
        self._beside: tuple[LiveLayer, ...] = ()  # the layers the limits were last reduced for

    def beside(self, layers: tuple[LiveLayer, ...]) -> None:
        """Plan the moves that follow within what ``layers`` leave of the limits (the robot's
        own without layers): their sum with the layers then keeps the robot's limits."""
        if len(layers) == len(self._beside) and all(a is b for a, b in zip(layers, self._beside, strict=True)):
            return
        self._beside = layers
        self.taken = reserved(layers, self.full.joints)
        self.limits = headroom(self.full, self.taken) if layers else self.full
        self.generator = MoveGenerator(self.limits)

    def plan_layer(
        self, timeline: Timeline, layers: tuple[LiveLayer, ...], version: int, command: Command, switch_s: float
    ) -> Plan:
        """A layer started, reweighted or faded out at ``switch_s``: proven with the moves on
        the timeline and the other layers, each at its peak, within the robot's limits.
        LimitError (what breaks, in degrees) where it is not; KeyError for a layer not running."""
        copy = timeline.copy(self.generator)
        joints = self.full.joints
        # the pieces still to run, and the last (the robot rests on its end once every piece is over)
        pieces = copy.pieces
        base = timeline_peaks([p.curve for p in pieces[:-1] if p.end_s > switch_s] + [pieces[-1].curve], joints)
        if isinstance(command, LayerStart):
            owner = command.layer_id
            others = layers
            layer, note = self._new_layer(command, switch_s), ""
            taken = reserved(tuple(others), joints)
            problem = prove(self.full, base, taken + layer.peaks.spread())
            if problem is not None:
                raise LimitError(f"the layer would break a limit: {problem}")
        else:
            assert isinstance(command, LayerChange)
            owner = command.layer_id
            old = next((layer for layer in layers if layer.owner == owner), None)
            if old is None:
                raise KeyError(owner)
            others = tuple(layer for layer in layers if layer is not old)
            taken = reserved(others, joints)
            layer, note = self._changed(old, command, switch_s, base, taken)
        headroom(self.full, taken + layer.peaks.spread())  # LimitError where the moves would have no room
        plan = Plan(copy.version, switch_s, copy.pieces, commands=dict(self.commands), paused=self.paused)
        plan.layers, plan.layers_version = (*others, layer), version
        plan.layer_sum = LayerSum(plan.layers, joints)
        # the move generator the loop brings the robot back onto the timeline with after a gap
        plan.generator = MoveGenerator(headroom(self.full, reserved(plan.layers, joints)))
        if isinstance(command, LayerChange):
            plan.endings.append(Ending(command.change_id, Outcome.COMPLETED, note))
        return plan

    def _new_layer(self, command: LayerStart, switch_s: float) -> LiveLayer:
        motion = command.motion
        curve = motion.curve
        columns = np.array([self.names.index(n) for n in motion.joints], dtype=np.intp)
        ends = math.inf
        if not curve.periodic:
            end = curve.evaluate([curve.end_s])[:, 0, :]
            if np.abs(end[1:]).max() > AT_REST:
                raise LimitError("a one-shot layer must end at rest (its velocity and acceleration 0 at its end)")
            if np.abs(end[0]).max() <= AT_REST:
                ends = switch_s + curve.duration_s  # it ends by itself, adding nothing
        envelope = eased_weight(np.zeros(3), command.weight, switch_s, command.fade_in_s)
        layer = LiveLayer(
            command.layer_id,
            columns,
            curve,
            switch_s,
            envelope,
            ends,
            Peaks.none(0),
            command.weight,
            fade_in_s=command.fade_in_s,
        )
        return dataclasses.replace(layer, peaks=self._peaks(layer, switch_s))

    def _peaks(self, layer: LiveLayer, from_s: float) -> Peaks:
        """What the layer takes of the limits from ``from_s``: its contribution's exact peaks,
        and what fading in again after a gap may reach (at any phase of its curve)."""
        joints = self.full.joints
        return contribution_peaks(layer, from_s, joints).widest(fade_bound(layer, joints))

    def _changed(
        self, old: LiveLayer, command: LayerChange, switch_s: float, base: Peaks, taken: Peaks
    ) -> tuple[LiveLayer, str]:
        """The layer with its weight eased to the command's from ``switch_s``: over the time
        asked for, or the shortest that keeps the limits (doubling), with a note if longer."""
        start = old.weight_at(switch_s)
        target = 0.0 if command.end else command.weight

        def made(over_s: float) -> LiveLayer:
            envelope = joined(old.envelope, eased_weight(start, target, switch_s, over_s))
            ends = min(old.ends_s, switch_s + over_s) if command.end else old.ends_s
            layer = dataclasses.replace(old, envelope=envelope, weight=target, ends_s=ends, fading_out=command.end)
            return dataclasses.replace(layer, peaks=self._peaks(layer, switch_s))

        over, why = fade_time(lambda s: made(s).peaks.spread(), self.full, base, taken, command.over_s)
        what = "fading out" if command.end else f"easing to weight {command.weight:g}"
        return made(over), f"{what} over {over:.3g} s" + ("" if why is None else f" ({why})")

    def plan(
        self, timeline: Timeline, batch: list[Command], switch_s: float, between: Callable[[], None] = lambda: None
    ) -> Plan:
        """The batch, in order, on a copy of ``timeline`` from ``switch_s`` on. A command that a
        later one replaces before it began is not planned (a burst of targets costs one plan),
        but what it asked stands: the joints the later one does not name keep its targets, and
        where the later one is refused, it is planned after all (a refused command changes
        nothing). ``between`` is called before each command is planned (a planning thread waits
        there for the loop to be asleep). Raises :class:`NotYet` where a cancel finds no stop
        that fits yet."""
        copy = timeline.copy(self.generator)  # its pieces and version read together, as one
        plan = Plan(copy.version, switch_s, [], commands=dict(self.commands), paused=self.paused)
        superseded: list[Planned] = []  # the burst's commands a later one replaces, oldest first
        for index, command in enumerate(batch):
            between()
            if _superseded(batch, index):
                assert isinstance(command, Goto | Play | Target)
                superseded.append(command)
                continue
            if isinstance(command, Goto | Play | Target) and superseded:
                self._burst(copy, superseded, command, switch_s, plan)
                superseded = []
            elif isinstance(command, Cancel):
                self._cancel(copy, command.move_id, switch_s, plan)
            elif isinstance(command, Pause):
                self._pause(copy, command.move_id, switch_s, plan)
            elif isinstance(command, Resume):
                self._resume(copy, command.move_id, switch_s, plan)
            elif isinstance(command, Seek):
                self._seek(copy, command, switch_s, plan)
            elif isinstance(command, Goto | Play | Target):
                self._apply(copy, command, switch_s, plan)
        plan.pieces = copy.pieces
        live = set(copy.owners_after(switch_s))
        plan.commands = {k: v for k, v in plan.commands.items() if k in live}
        ended = {ending.move_id for ending in plan.endings}  # started and ended in one batch: ended
        plan.notes = {k: v for k, v in plan.notes.items() if k not in ended}
        return plan

    # ------------------------------------------------------------------------ commands
    def _burst(
        self, timeline: Timeline, superseded: list[Planned], command: Planned, switch_s: float, plan: Plan
    ) -> None:
        """``command``, which replaces the ``superseded`` before they began: the joints it does
        not name keep what the latest of them asked (back to a play, whose joints are not
        targets). Refused, the latest of them that plans is planned instead; the others end
        replaced."""
        tried = [*superseded, command]
        for k in range(len(tried) - 1, -1, -1):
            chosen = _with_targets_of(tried[k], tried[:k])
            if self._apply(timeline, chosen, switch_s, plan) or k == 0:
                break
        for other in tried[:k]:
            if not isinstance(other, Target):
                plan.endings.append(Ending(other.move_id, Outcome.REPLACED, "a newer move took over before it began"))

    def _apply(
        self, timeline: Timeline, command: Planned, switch_s: float, plan: Plan, queue: bool | None = None
    ) -> bool:
        """Plan ``command`` onto ``timeline``; False where it is refused (the timeline and the
        paused motion are left as they were)."""
        owner = TARGET_OWNER if isinstance(command, Target) else command.move_id
        queued = (command.queue if not isinstance(command, Target) else False) if queue is None else queue
        paused = plan.paused
        if paused is not None and queue is None and queued and owner != TARGET_OWNER:
            # it runs after the paused motion, once resumed
            plan.paused = dataclasses.replace(paused, behind=(*paused.behind, command))
            plan.notes[owner] = ""
            return True
        try:
            start, t0 = timeline.start_of_next(switch_s, queued)
            hold_rad = timeline.target(switch_s, queued)
            pieces, note = self._pieces(timeline, command, start, t0, hold_rad, owner)
        except LimitError as err:
            if owner != TARGET_OWNER:
                plan.endings.append(Ending(owner, Outcome.REFUSED, str(err)))
                plan.commands.pop(owner, None)
            return False
        if paused is not None and queue is None:
            plan.paused = None  # a new move takes over from the paused motion and what waited for it
            for waiting in (paused.owner, *(c.move_id for c in paused.behind if not isinstance(c, Target))):
                plan.endings.append(Ending(waiting, Outcome.REPLACED, "a newer move took over (it was paused)"))
        for replaced in timeline.command(switch_s, pieces, queued):
            if replaced != TARGET_OWNER:
                plan.endings.append(Ending(replaced, Outcome.REPLACED, "a newer move took over"))
        if owner == TARGET_OWNER:
            return True
        if not pieces:  # already there
            plan.endings.append(Ending(owner, Outcome.COMPLETED, "already there"))
            return True
        plan.notes[owner] = note
        plan.commands[owner] = command
        return True

    def _pieces(
        self, timeline: Timeline, command: Planned, start: JointState, t0: float, hold_rad: FloatArray, owner: int
    ) -> tuple[list[Piece], str]:
        if isinstance(command, Play):
            motion = command.motion.on(self.names, hold_rad)
            if self.limits is not self.full:  # beside layers: the motion and they, at their peaks
                problem = prove(
                    self.full, curve_peaks(motion, np.arange(self.full.joints), self.full.joints), self.taken
                )
                if problem is not None:
                    raise LimitError(f"with the layers running, the motion would break a limit: {problem}")
            if command.start_mono_s is not None:
                return self._timed_start(timeline, start, motion, command, t0, owner), ""
            return timeline.into_motion(start, motion, command.loops, t0, owner), ""
        target = held(command.target_rad, hold_rad)
        goto = command if isinstance(command, Goto) else Goto(owner, target, None, "minjerk", False)
        return self._goto(timeline, start, target, t0, goto, owner)

    def _timed_start(
        self, timeline: Timeline, start: JointState, motion: PiecewisePolynomial, command: Play, t0: float, owner: int
    ) -> list[Piece]:
        """A play that begins at a time of its own (``start_mono_s``): its first state reached
        ahead of then (a motion that starts moving, exactly then) and waited in; LimitError
        where that cannot be done in the time left."""
        assert command.start_mono_s is not None
        at = command.start_mono_s - self.loop_t0
        left = at - t0
        if left <= 0:
            raise LimitError(f"its start time was {-left:.3f} s ago by the time it could be planned")
        first = JointState.of(motion, motion.start_s)
        pieces = timeline.moves_to(start, first, t0, None if first.is_at_rest else left, owner)
        reached = pieces[-1].end_s if pieces else t0
        if reached > at + 1e-6:
            raise LimitError(
                f"reaching the motion's first pose takes {reached - t0:.3f} s within the limits; its start is "
                f"{left:.3f} s away"
            )
        if first.is_at_rest and reached < at:
            pieces = [
                *pieces,
                dataclasses.replace(hold(first.positions_rad, reached, owner), end_s=at, timed=True),
            ]
        end = math.inf if command.loops is None else at + motion.duration_s * command.loops
        return [*pieces, Piece(motion, at, end, motion=True, owner=owner)]

    def _goto(
        self, timeline: Timeline, start: JointState, target: FloatArray, t0: float, goto: Goto, owner: int
    ) -> tuple[list[Piece], str]:
        """A goto's pieces: as fast as the limits allow, or timed with its ease (falling back on
        the move generator's own timed move where no ease keeps the position limits, unless the
        goto is strict: then it is refused)."""
        goal = JointState.at_rest(target)
        duration = goto.duration_s
        if duration is None:
            return timeline.moves_to(start, goal, t0, None, owner), ""
        if start.same_as(goal):  # there already: it holds for its duration (a pause in a script)
            return [dataclasses.replace(hold(target, t0, owner), end_s=t0 + duration, timed=True)], ""
        amount = {} if goto.amount is None else {"amount": goto.amount}
        try:
            curve, note = eased(
                start.as_array(), target, self.limits, duration, goto.ease, strict=goto.strict, **amount
            )
        except LimitError as err:
            if goto.strict:
                raise
            pieces = timeline.moves_to(start, goal, t0, duration, owner)
            return pieces, f"{err}; a time-optimal move of at least {duration:g} s instead"
        return [Piece(curve, t0, t0 + curve.duration_s, owner=owner, timed=True)], note

    def _cancel(self, timeline: Timeline, move_id: int, switch_s: float, plan: Plan) -> None:
        """A cancelled move stops smoothly where it is at ``switch_s`` (one still queued is
        dropped), and the moves queued behind it are planned again from where they now start."""
        paused = plan.paused
        if paused is not None and move_id in (paused.owner, *(getattr(c, "move_id", None) for c in paused.behind)):
            if move_id == paused.owner:  # what waited behind it goes on from where the robot rests
                plan.paused = None
                plan.endings.append(Ending(move_id, Outcome.CANCELLED, "cancelled while paused"))
                for waiting in paused.behind:
                    self._apply(timeline, waiting, switch_s, plan, queue=True)
            else:
                kept = tuple(c for c in paused.behind if getattr(c, "move_id", None) != move_id)
                plan.paused = dataclasses.replace(paused, behind=kept)
                plan.endings.append(Ending(move_id, Outcome.CANCELLED, "cancelled before it began"))
            return
        after = [o for o in timeline.owners_after(switch_s) if o not in (0, TARGET_OWNER)]
        if move_id not in after:
            return  # over already (its report is on its way)
        at = after.index(move_id)
        behind = after[at + 1 :]
        # under way: in charge, or with a move onto it in charge (a seek's or a resume's, whose
        # pieces come first; the motion's own ran before the switch)
        begun = any(p.owner == move_id and p.t0_s < switch_s for p in timeline.pieces)
        if timeline.owner_at(switch_s) == move_id or begun:
            for ahead in after[:at]:  # the moves onto it end with it
                plan.endings.append(Ending(ahead, Outcome.CANCELLED, "stopped: the motion it led onto was cancelled"))
                plan.commands.pop(ahead, None)
            state = JointState.from_array(timeline.state(switch_s))
            try:
                ramp = self.generator.stop(state)
            except LimitError as err:
                raise NotYet(str(err)) from None
            piece = (
                hold(state.positions_rad, switch_s, move_id)
                if ramp is None
                else Piece(ramp, switch_s, switch_s + ramp.duration_s, owner=move_id)
            )
            timeline.replace([*timeline.before(switch_s), piece])
            plan.cancelled.add(move_id)
        else:
            timeline.without([move_id, *behind])
            plan.endings.append(Ending(move_id, Outcome.CANCELLED, "cancelled before it began"))
        plan.commands.pop(move_id, None)
        for owner in behind:  # each from where the one before it now ends
            command = plan.commands.get(owner)
            if command is not None:
                self._apply(timeline, command, switch_s, plan, queue=True)

    # ----------------------------------------------------------------- pause, resume, seek
    def _playing(self, timeline: Timeline, switch_s: float, plan: Plan) -> tuple[Play, Piece, float] | None:
        """The play in charge at ``switch_s``: its command, its motion's piece, and how far into
        the play it is then (0 while it still blends in); None where no play is."""
        owner = timeline.owner_at(switch_s)
        command = plan.commands.get(owner)
        if not isinstance(command, Play):
            return None
        piece = next((p for p in timeline.pieces if p.owner == owner and p.motion), None)
        if piece is None:
            return None
        return command, piece, min(max(0.0, switch_s - piece.t0_s), piece.end_s - piece.t0_s)

    def _stopped_at(self, timeline: Timeline, switch_s: float, move_id: int) -> Piece:
        """The stop to rest from the state at ``switch_s``, owned by ``move_id``."""
        state = JointState.from_array(timeline.state(switch_s))
        try:
            ramp = self.generator.stop(state)
        except LimitError as err:
            raise NotYet(str(err)) from None
        if ramp is None:
            return hold(state.positions_rad, switch_s, move_id)
        return Piece(ramp, switch_s, switch_s + ramp.duration_s, owner=move_id)

    def _pause(self, timeline: Timeline, move_id: int, switch_s: float, plan: Plan) -> None:
        """The play in charge comes to rest from ``switch_s`` (the pause's own move), and waits,
        with the moves queued behind it, to be resumed where it was."""
        if plan.paused is not None:
            plan.endings.append(Ending(move_id, Outcome.COMPLETED, "already paused"))
            return
        playing = self._playing(timeline, switch_s, plan)
        if playing is None:
            plan.endings.append(Ending(move_id, Outcome.REFUSED, "nothing is playing to pause"))
            return
        command, piece, at = playing
        after = [o for o in timeline.owners_after(switch_s) if o not in (0, TARGET_OWNER, piece.owner)]
        behind = tuple(plan.commands[o] for o in after if o in plan.commands)
        ramp = self._stopped_at(timeline, switch_s, move_id)
        # what the play ran is nobody's now: it has not ended, only paused
        ran = [dataclasses.replace(p, owner=0) if p.owner == piece.owner else p for p in timeline.before(switch_s)]
        timeline.replace([*ran, ramp])
        plan.paused = Paused(piece.owner, command, piece.curve, at, piece.end_s - piece.t0_s, behind)
        plan.notes[move_id] = ""

    def _onto(
        self, timeline: Timeline, paused: Paused, at_s: float, switch_s: float, move_id: int, plan: Plan
    ) -> list[Piece]:
        """A move (the command's own) from the state at ``switch_s`` onto the play ``at_s`` into
        it, then the play from there: its own timing on, as if it had never stopped."""
        start = JointState.from_array(timeline.state(switch_s))
        curve = self.generator.move(start, JointState.from_array(paused.state(at_s)))
        arrive = switch_s + (0.0 if curve is None else curve.duration_s)
        t0 = arrive - at_s
        pieces = [] if curve is None else [Piece(curve, switch_s, arrive, owner=move_id)]
        pieces.append(Piece(paused.motion, t0, t0 + paused.span_s, motion=True, owner=paused.owner))
        if curve is None:
            plan.endings.append(Ending(move_id, Outcome.COMPLETED, "there already"))
        else:
            plan.notes[move_id] = ""
        return pieces

    def _resume(self, timeline: Timeline, move_id: int, switch_s: float, plan: Plan) -> None:
        """The paused play goes on from where it paused, reached with a move from where the
        robot is; then what was queued behind it."""
        paused = plan.paused
        if paused is None:
            plan.endings.append(Ending(move_id, Outcome.REFUSED, "nothing is paused to resume"))
            return
        try:
            pieces = self._onto(timeline, paused, paused.at_s, switch_s, move_id, plan)
        except LimitError as err:
            plan.endings.append(Ending(move_id, Outcome.REFUSED, f"no move back onto the motion: {err}"))
            return
        timeline.replace([*timeline.before(switch_s), *pieces])
        plan.paused = None
        plan.commands[paused.owner] = paused.command
        for command in paused.behind:
            self._apply(timeline, command, switch_s, plan, queue=True)

    def _seek(self, timeline: Timeline, command: Seek, switch_s: float, plan: Plan) -> None:
        """The play (or the paused one) taken ``command.t_s`` into it with a move: playing, onto
        its state there and on from there; paused, to its pose there, at rest, still paused."""
        move_id, at = command.move_id, command.t_s
        paused = plan.paused
        queued: list[Piece] = []
        if paused is None:
            playing = self._playing(timeline, switch_s, plan)
            if playing is None:
                plan.endings.append(Ending(move_id, Outcome.REFUSED, "nothing is playing (or paused) to seek in"))
                return
            play, piece, _ = playing
            paused = Paused(piece.owner, play, piece.curve, 0.0, piece.end_s - piece.t0_s)
            index = timeline.pieces.index(piece)
            queued = timeline.pieces[index + 1 :]
        if not 0.0 <= at < paused.span_s:
            plan.endings.append(
                Ending(move_id, Outcome.REFUSED, f"seek to {at:g} s: the motion plays {paused.span_s:g} s")
            )
            return
        try:
            if plan.paused is not None:  # to the pose there, at rest; resumed from there
                start = JointState.from_array(timeline.state(switch_s))
                target = JointState.at_rest(paused.state(at)[0])
                pieces = timeline.moves_to(start, target, switch_s, None, move_id)
                plan.paused = dataclasses.replace(paused, at_s=at)
                if pieces:
                    plan.notes[move_id] = ""
                else:
                    plan.endings.append(Ending(move_id, Outcome.COMPLETED, "there already"))
                timeline.replace([*timeline.before(switch_s), *(pieces or [hold(target.positions_rad, switch_s)])])
                return
            pieces = self._onto(timeline, paused, at, switch_s, move_id, plan)
        except LimitError as err:
            plan.endings.append(Ending(move_id, Outcome.REFUSED, f"no move there: {err}"))
            return
        delay = pieces[-1].end_s - (queued[0].t0_s if queued else pieces[-1].end_s)
        timeline.replace([*timeline.before(switch_s), *pieces, *(p.shifted(delay) for p in queued)])


def _superseded(batch: list[Command], index: int) -> bool:
    """Whether a later command of the batch replaces this one before it could begin: a goto,
    play or target followed, with no cancel between, by one that is not queued."""
    if not isinstance(batch[index], Goto | Play | Target):
        return False
    for later in batch[index + 1 :]:
        if isinstance(later, Cancel):
            return False
        if isinstance(later, Target) or (isinstance(later, Goto | Play) and not later.queue):
            return True
    return False


def _with_targets_of(command: Planned, earlier: list[Planned]) -> Planned:
    """``command`` (a goto or target) with the joints it does not name (NaN) given the targets
    of the latest of ``earlier`` that names them, back to the last play among them; a play as
    it is."""
    if isinstance(command, Play):
        return command
    target = np.array(command.target_rad, dtype=np.float64)
    for before in reversed(earlier):
        if isinstance(before, Play):
            break
        target = np.where(np.isnan(target), before.target_rad, target)
    return dataclasses.replace(command, target_rad=target)


def lead_s(rate_hz: float, plan_s: float) -> float:
    """How far ahead of the goals a plan's switch time is put: three cycles and at least 10 ms,
    or twice what planning has lately taken if that is longer."""
    return max(3.0 / rate_hz, 0.010, 2.0 * plan_s)


__all__ = ["TARGET_OWNER", "Ending", "NotYet", "Paused", "Plan", "Planned", "Planner", "held", "lead_s"]
