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

from motionkit.curve import FloatArray
from motionkit.eases import eased
from motionkit.errors import LimitError
from motionkit.layers import (
    AT_REST,
    LiveLayer,
    Peaks,
    contribution_peaks,
    curve_peaks,
    eased_weight,
    fade_time,
    headroom,
    joined,
    prove,
    reserved,
    timeline_peaks,
)
from motionkit.limits import JointLimits
from motionkit.messages import Cancel, Command, Goto, LayerChange, LayerStart, Outcome, Play, Target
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
    layers_version: int = -1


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
        plan = Plan(copy.version, switch_s, copy.pieces, commands=dict(self.commands))
        plan.layers, plan.layers_version = (*others, layer), version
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
        whole = LiveLayer.every_joint(columns, self.full.joints)
        layer = LiveLayer(
            command.layer_id, columns, curve, switch_s, envelope, ends, Peaks.none(0), command.weight, whole=whole
        )
        return dataclasses.replace(layer, peaks=contribution_peaks(layer, switch_s, self.full.joints))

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
            return dataclasses.replace(layer, peaks=contribution_peaks(layer, switch_s, self.full.joints))

        over, why = fade_time(lambda s: made(s).peaks.spread(), self.full, base, taken, command.over_s)
        what = "fading out" if command.end else f"easing to weight {command.weight:g}"
        return made(over), f"{what} over {over:.3g} s" + ("" if why is None else f" ({why})")

    def plan(
        self, timeline: Timeline, batch: list[Command], switch_s: float, between: Callable[[], None] = lambda: None
    ) -> Plan:
        """The batch, in order, on a copy of ``timeline`` from ``switch_s`` on. A command that a
        later one replaces before it began is not planned at all (a burst of targets costs one
        plan). ``between`` is called before each command is planned (a planning thread waits
        there for the loop to be asleep). Raises :class:`NotYet` where a cancel finds no stop
        that fits yet."""
        copy = timeline.copy(self.generator)  # its pieces and version read together, as one
        plan = Plan(copy.version, switch_s, [], commands=dict(self.commands))
        for index, command in enumerate(batch):
            between()
            if _superseded(batch, index):
                if isinstance(command, Goto | Play):
                    plan.endings.append(
                        Ending(command.move_id, Outcome.REPLACED, "a newer move took over before it began")
                    )
                continue
            if isinstance(command, Cancel):
                self._cancel(copy, command.move_id, switch_s, plan)
            elif isinstance(command, Goto | Play | Target):
                self._apply(copy, command, switch_s, plan)
        plan.pieces = copy.pieces
        live = set(copy.owners_after(switch_s))
        plan.commands = {k: v for k, v in plan.commands.items() if k in live}
        return plan

    # ------------------------------------------------------------------------ commands
    def _apply(
        self, timeline: Timeline, command: Planned, switch_s: float, plan: Plan, queue: bool | None = None
    ) -> None:
        owner = TARGET_OWNER if isinstance(command, Target) else command.move_id
        queued = (command.queue if not isinstance(command, Target) else False) if queue is None else queue
        try:
            start, t0 = timeline.start_of_next(switch_s, queued)
            hold_rad = timeline.target(switch_s, queued)
            pieces, note = self._pieces(timeline, command, start, t0, hold_rad, owner)
        except LimitError as err:
            if owner != TARGET_OWNER:
                plan.endings.append(Ending(owner, Outcome.REFUSED, str(err)))
                plan.commands.pop(owner, None)
            return
        for replaced in timeline.command(switch_s, pieces, queued):
            if replaced != TARGET_OWNER:
                plan.endings.append(Ending(replaced, Outcome.REPLACED, "a newer move took over"))
        if owner == TARGET_OWNER:
            return
        if not pieces:  # already there
            plan.endings.append(Ending(owner, Outcome.COMPLETED, "already there"))
            return
        plan.notes[owner] = note
        plan.commands[owner] = command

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
            return timeline.into_motion(start, motion, command.loops, t0, owner), ""
        target = held(command.target_rad, hold_rad)
        goto = command if isinstance(command, Goto) else Goto(owner, target, None, "minjerk", False)
        return self._goto(timeline, start, target, t0, goto, owner)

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
        after = [o for o in timeline.owners_after(switch_s) if o not in (0, TARGET_OWNER)]
        if move_id not in after:
            return  # over already (its report is on its way)
        behind = after[after.index(move_id) + 1 :]
        if timeline.owner_at(switch_s) == move_id:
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


def lead_s(rate_hz: float, plan_s: float) -> float:
    """How far ahead of the goals a plan's switch time is put: three cycles and at least 10 ms,
    or twice what planning has lately taken if that is longer."""
    return max(3.0 / rate_hz, 0.010, 2.0 * plan_s)


__all__ = ["TARGET_OWNER", "Ending", "NotYet", "Plan", "Planned", "Planner", "held", "lead_s"]
