"""A live robot for scripts: ``motionkit.connect``, non-blocking moves, new targets mid-motion.

::

    with motionkit.connect("profiles/pan-tilt/robot.toml") as head:   # the built-in emulated chain
        look = head.goto(pose_deg={"pan": 40.0}, duration_s=1.0)       # returns at once
        ...                                                            # the script goes on
        head.goto(pose_deg={"pan": -30.0, "tilt": 10.0})               # a change of mind, mid-move
        head.play("profiles/pan-tilt/scan.toml").wait()                 # blends in, then waits

The real-time loop (the player's: deadlines, the runtime guard, tracking, gaps, the smooth stop,
the bus watchdog) runs in a process of its own, so a script busy with Python work of its own
never holds it up (a thread would share the interpreter's lock with the script). The script
talks to it over a pipe; the commanded and measured state comes back through shared memory,
written every cycle. This module is the one place that opens a bus for a script: the built-in
emulated chain (``port=None``), the servo model in real time (``port="sim"``), or a serial port.

Every new move starts from the commanded state of that moment (position, velocity and
acceleration continuous) and is planned by the move generator within the robot's limits. A
fault (communication, a servo's hardware error, tracking) ends in the smooth stop, and is raised
from the next call or ``wait()`` as the error it was (:class:`CommError`, :class:`ServoError`,
:class:`PlayError`).
"""

from __future__ import annotations

import contextlib
import math
import signal
import socket
import subprocess
import sys
import time
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from multiprocessing import shared_memory
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from motionkit.curve import FloatArray, JointCurve, join
from motionkit.errors import InputError, LimitError, MotionkitError, PlayError
from motionkit.limits import RETIME_MARGIN, JointLimits, LimitReport, check_limits
from motionkit.messages import (
    Cancel,
    Close,
    Closed,
    Command,
    Ended,
    Failed,
    Fault,
    Goto,
    LayerChange,
    LayerStart,
    MoveReport,
    Outcome,
    Pause,
    Play,
    Ready,
    Reply,
    Resume,
    Seek,
    SharedLayout,
    SharedState,
    Start,
    Stop,
    Target,
)
from motionkit.numbers import real
from motionkit.profiles.motion import Playable
from motionkit.profiles.robot import Robot
from motionkit.stream import check_loops

_READY_TIMEOUT_S = 60.0  # to open the bus (an emulator to start, every servo pinged)
_CLOSE_TIMEOUT_S = 30.0  # to stop smoothly and let go
# A loop that has published nothing for this long is not running (stopped, or starved of the
# CPU): every call says so rather than wait on it. Its servos' watchdog (0.5 s) has stopped them.
STALE_S = 2.0
_LONGEST_MOVE_S = 1e4  # a timed move's longest duration, seconds (as a motion file's times)


@dataclass(frozen=True)
class LiveState:
    """The live robot's state at loop time ``t_s`` (seconds since it connected): the commanded
    positions, velocities and accelerations of the last goal sent, and the last measured
    positions (NaN until the first reading), all (joints,); ``rate_hz``: the rate the loop has
    achieved lately (below the one asked for when the host cannot keep up)."""

    t_s: float
    positions_rad: FloatArray
    velocities_rad_s: FloatArray
    accelerations_rad_s2: FloatArray
    measured_positions_rad: FloatArray
    rate_hz: float = math.nan
    scheduling: str = ""  # how the OS schedules the loop (real-time or the default, and why)


class LiveRecording:
    """The samples of a live session (see :meth:`LiveRobot.record`): ``times_s`` (loop time,
    from the first sample) and ``positions_rad`` (samples, joints)."""

    def __init__(self, robot: LiveRobot, rate_hz: float, measured: bool) -> None:
        import threading

        self._robot, self._period_s, self._measured = robot, 1.0 / rate_hz, measured
        self._times: list[float] = []
        self._poses: list[FloatArray] = []
        self._rates: list[tuple[FloatArray, FloatArray]] = []  # commanded velocities and accelerations
        self._gaps: list[int] = []  # the loop's gaps in its goals so far, at each sample
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._sample, name="motionkit-record", daemon=True)

    def __enter__(self) -> LiveRecording:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._done.set()
        self._thread.join(5.0)

    def _sample(self) -> None:
        robot = self._robot
        while not self._done.wait(self._period_s):
            try:
                shared = robot._shared_state()
            except PlayError:
                return  # the loop is gone: the samples end here, and the script hears why from its next call
            t = shared.measured_t_s if self._measured else shared.t_s
            pose = shared.measured_positions_rad if self._measured else shared.positions_rad
            if (self._times and t < self._times[-1] + 0.5 * self._period_s) or not np.all(np.isfinite(pose)):
                continue  # the loop has not moved on far (a thread wakes late, then early), or no reading yet
            self._times.append(float(t))
            self._poses.append(np.array(pose, dtype=np.float64))
            self._rates.append((np.array(shared.velocities_rad_s), np.array(shared.accelerations_rad_s2)))
            self._gaps.append(shared.gaps)

    @property
    def times_s(self) -> FloatArray:
        t = np.array(self._times, dtype=np.float64)
        return t - t[0] if t.size else t

    @property
    def positions_rad(self) -> FloatArray:
        return np.array(self._poses, dtype=np.float64).reshape(-1, len(self._robot.names))

    def save(self, output: str | Path, tolerance_deg: float = 0.5, method: str | None = None) -> dict[str, Any]:
        """The samples written as the motion file ``output`` (its robot named relative to it),
        keyframes reduced to those ``method`` needs to pass within ``tolerance_deg`` of every
        sample, then checked exactly: the check document (``ok``, ``violations``...). By default
        a commanded recording is saved as quintic keyframes with the velocity and acceleration
        the loop commanded there (their curve follows the session's closely, so it keeps the
        limits it kept), a measured one as a natural spline. See :func:`fit_recording` for what
        is done where the curve would still break a limit (``stretched_by``: 1, not slowed), and
        after a gap in the loop's goals (``slowed_at_gaps``: the time given at each, where the
        robot stood still and the curve needs time to stop within the limits; the rest of the
        take keeps the session's timing)."""
        import os

        from motionkit.files import output_target, resolve
        from motionkit.profiles import write_motion
        from motionkit.profiles.report import check_document
        from motionkit.profiles.writer import MotionText, array

        t, poses = self.times_s, self.positions_rad
        if t.size < 2:
            raise InputError(f"a motion needs 2 samples or more, {t.size} recorded: nothing written")
        tolerance = math.radians(real(tolerance_deg, "tolerance_deg"))
        rates = None
        if not self._measured and method in (None, "quintic"):
            rates = (np.array([v for v, _ in self._rates]), np.array([a for _, a in self._rates]))
        gaps = np.flatnonzero(np.diff(np.array(self._gaps)) > 0) + 1  # the samples a gap came before
        chosen = method or ("natural" if rates is None else "quintic")
        fit = fit_recording(t, poses, self._robot.limits, tolerance, chosen, rates, gaps.tolist())
        stretch = fit.stretched_by
        slowed = "".join(
            f" {extra:.3f} s more after the gap in the goals at {at:.2f} s (the robot stood still there)."
            for at, extra in fit.slowed
        )
        options: list[dict[str, str]] = [{} for _ in fit.kept]
        if fit.rates is not None:  # (slowed by the stretch, as the times are)
            for row, k in zip(options, fit.kept, strict=True):
                row["velocity_deg_s"] = array(np.degrees(fit.rates[0][k]) / stretch)
                row["acceleration_deg_s2"] = array(np.degrees(fit.rates[1][k]) / stretch**2)
        target = output_target(Path(output))
        text = MotionText(
            name=target.stem,
            robot=os.path.relpath(resolve(self._robot.robot.path), target.parent),
            joints=self._robot.names,
            method=fit.method,
            comments=[
                f"Recorded live: {t.size} samples of the {'measured' if self._measured else 'commanded'} "
                f"positions, {fit.kept.size} kept as keyframes (within {tolerance_deg:g} deg of every sample)"
                + (", with the velocities and accelerations commanded there" if fit.rates is not None else "")
                + ("." if stretch == 1.0 else f", slowed {stretch:.3f} x to keep the limits the spline would break.")
                + slowed
                + ("" if fit.note is None else f" {fit.note}"),
            ],
            keyframes=[
                (float(fit.times_s[k] * stretch), np.degrees(fit.poses_rad[k]).tolist(), row)
                for k, row in zip(fit.kept, options, strict=True)
            ],
        ).render()
        document = check_document(write_motion(target, text))
        document["stretched_by"] = stretch
        document["slowed_at_gaps"] = [{"at_s": at, "extra_s": extra} for at, extra in fit.slowed]
        return document


@dataclass(frozen=True, eq=False)
class RecordingFit:
    """How a recording is saved: the method, the samples kept as keyframes (of ``times_s`` and
    ``poses_rad``: the recording's own samples, with those of the stop put in at each gap), the
    commanded velocities and accelerations (samples, joints) where the keyframes carry them, the
    uniform slow-down applied (1: none), a note on a method changed, and the time each gap was
    given as ``(at_s, extra_s)`` (the session's time of the gap)."""

    method: str
    kept: Any
    rates: tuple[FloatArray, FloatArray] | None
    stretched_by: float
    note: str | None = None
    times_s: Any = None
    poses_rad: Any = None
    slowed: tuple[tuple[float, float], ...] = ()


def fit_recording(
    times_s: FloatArray,
    poses_rad: FloatArray,
    limits: JointLimits,
    tolerance_rad: float,
    method: str = "natural",
    rates: tuple[FloatArray, FloatArray] | None = None,
    gaps: Sequence[int] = (),
) -> RecordingFit:
    """The keyframes of a recording: the samples ``method`` needs to pass within
    ``tolerance_rad`` of every sample (with ``rates``, quintic keyframes carrying the commanded
    velocity and acceleration of each), and the samples around any limit the curve breaks where
    the session kept it, until it breaks none (16 rounds at most). A natural spline that swings
    past a joint's range between samples resting at its edge is the monotone family instead; a
    curve that still breaks a limit after that is slowed uniformly until it passes.

    ``gaps`` (with ``rates``): the samples before which the loop had a gap in its goals. The
    commanded state stopped dead there (the robot taken at rest where it stood), which no curve
    within the limits does, and a take fitted through it was slowed as a whole (2.8-5 x for one
    60 ms stall). Instead, the stretch is fitted again: from the state before the gap, the stop
    a robot within its limits would make and the move back to where the session went on, each
    within nine tenths of the acceleration limits, sampled as the loop was; the samples after it later by what
    that takes beyond the gap itself (said in ``slowed``), the rest of the take on its own time."""
    from motionkit.families import interpolate
    from motionkit.families.reduction import reduce_keyframes

    t, poses = times_s, poses_rad
    slowed: tuple[tuple[float, float], ...] = ()
    if rates is not None and len(gaps):
        t, poses, rates, slowed = _refit_gaps(times_s, poses_rad, rates, gaps, limits)
    per_sample = None if rates is None else {"velocities_rad_s": rates[0], "accelerations_rad_s2": rates[1]}

    def fitted(method: str, per_sample: dict[str, FloatArray] | None) -> tuple[Any, LimitReport]:
        kept = reduce_keyframes(t, poses, tolerance_rad, method, per_sample=per_sample)
        for _ in range(16):  # a curve near the error may still overshoot a limit the session kept:
            options: dict[str, Any] = {key: values[kept] for key, values in (per_sample or {}).items()}
            report = check_limits(interpolate(t[kept], poses[kept], method, **options), limits)
            if report.ok:  # keep the samples around each breach too, and check again
                break
            at = np.searchsorted(t, [v.t_s for v in report.violations])
            kept = np.union1d(kept, np.clip((at[:, None] + np.arange(-2, 3)).ravel(), 0, t.size - 1))
        return kept, report

    kept, report = fitted(method, per_sample)
    note = None
    if any(v.quantity == "position" for v in report.violations) and method != "monotone":
        # a spline swings past a joint's range between samples held at its edge: the monotone
        # family never leaves the samples' range, which kept the limits
        note = f"Method monotone: a {method} curve left a joint's range between samples at its edge."
        method, rates, per_sample = "monotone", None, None
        kept, report = fitted(method, per_sample)
    stretch = max(1.0, report.stretch(limits) * (1.0 + RETIME_MARGIN)) if not report.ok else 1.0
    return RecordingFit(method, kept, rates, stretch, note, t, poses, slowed)


_GAP_SHARE = 0.9  # of the acceleration (and jerk) limits, for the stop and the move back put in at a gap


def _refit_gaps(
    times_s: FloatArray,
    poses_rad: FloatArray,
    rates: tuple[FloatArray, FloatArray],
    gaps: Sequence[int],
    limits: JointLimits,
) -> tuple[FloatArray, FloatArray, tuple[FloatArray, FloatArray], tuple[tuple[float, float], ...]]:
    """The samples with, at each gap (before sample ``i``), the stop from sample ``i - 1``'s
    state and the move back to sample ``i``'s, sampled at the recording's own spacing, and the
    samples from ``i`` on later by what that takes beyond the gap; the time given at each. A gap
    where no stop keeps a joint's range is left as it was."""
    from motionkit.moves import JointState, MoveGenerator
    from motionkit.timeline import Piece

    generator = MoveGenerator(limits.acceleration_share(_GAP_SHARE))  # the move back starts from rest
    spacing = float(np.median(np.diff(times_s))) if times_s.size > 1 else 0.02
    t, p, v, a = (list(x) for x in (times_s, poses_rad, rates[0], rates[1]))
    shift, slowed, done = 0.0, [], 0
    out_t: list[float] = []
    out: list[list[FloatArray]] = [[], [], []]

    def take(k_from: int, k_to: int) -> None:
        for k in range(k_from, k_to):
            out_t.append(t[k] + shift)
            for row, values in zip(out, (p, v, a), strict=True):
                row.append(values[k])

    for i in sorted(int(g) for g in gaps if 0 < int(g) < len(t)):
        take(done, i)
        done = i
        before = JointState(p[i - 1], v[i - 1], a[i - 1])
        after = JointState(p[i], v[i], a[i])
        try:
            stop = generator.stop(before)
            rest = before if stop is None else JointState.at_rest(stop(stop.end_s)[0])
            back = generator.move(rest, after)
        except LimitError:
            continue
        pieces = [c for c in (stop, back) if c is not None]
        if not pieces:
            continue
        curve = join(pieces)
        steps = np.arange(spacing, curve.duration_s - 0.5 * spacing, spacing)
        for u in steps:
            state = Piece(curve, 0.0, curve.duration_s).at_local(float(u))
            out_t.append(t[i - 1] + shift + float(u))
            for row, values in zip(out, state, strict=True):
                row.append(values)
        extra = max(0.0, (t[i - 1] + curve.duration_s) - t[i])
        shift += extra
        if extra > 0:
            slowed.append((float(times_s[i]), float(extra)))
    take(done, len(t))
    joints = poses_rad.shape[1]
    stacked = [np.array(row, dtype=np.float64).reshape(-1, joints) for row in out]
    return np.array(out_t), stacked[0], (stacked[1], stacked[2]), tuple(slowed)


class Move:
    """A move under way on a live robot: ``wait()`` for its report, ``done``, ``cancel()``."""

    def __init__(self, robot: LiveRobot, move_id: int) -> None:
        self.robot, self.id = robot, move_id
        self.cue: Any = None  # the sound a play started with (motionkit.audio.Cue), if any

    @property
    def done(self) -> bool:
        """Whether the move has ended (completed, replaced, stopped, refused or faulted); never
        waits. Raises PlayError if the loop is gone before the move ended (or the robot's fault)."""
        self.robot._pump(0.0)
        if self.id in self.robot._reports:
            return True
        self.robot._check()
        return False

    def wait(self, timeout_s: float | None = None) -> MoveReport:
        """Until the move ends; its report. Raises the robot's fault if it had one, LimitError
        for a move refused (no move reaches its target within the limits from where it would
        start), PlayError if the loop is gone or has stopped running, and TimeoutError after
        ``timeout_s`` (the move goes on)."""
        return self.robot._wait(self.id, timeout_s)

    def cancel(self) -> None:
        """Stop this move smoothly where it is (a queued one is dropped); the robot holds."""
        self.robot._send(Cancel(self.id))

    def __repr__(self) -> str:
        return f"Move({self.id}, {'done' if self.id in self.robot._reports else 'running'})"


class Layer(Move):
    """A layer running on a live robot (see :meth:`LiveRobot.layer`): ``wait()`` until it is
    over (faded out, played to its end, or ended by a stop), ``done``; its weight eased to a
    new one, or out. Each change returns a :class:`Move` that ends as the change gets under way
    (its message says over how long: longer than asked where faster would break a limit), or
    is refused (LimitError from its ``wait``)."""

    def set_weight(self, weight: float, over_s: float | None = None) -> Move:
        """Ease the weight to ``weight`` over ``over_s`` (None: as fast as the limits allow)."""
        return self.robot._layer_change(self.id, weight, over_s, end=False)

    def fade_out(self, over_s: float | None = None) -> Move:
        """Ease the weight to 0 over ``over_s`` (None: as fast as the limits allow); then it is over."""
        return self.robot._layer_change(self.id, 0.0, over_s, end=True)

    def stop(self) -> Move:
        """Fade out as fast as the limits allow."""
        return self.fade_out(None)

    def cancel(self) -> None:
        """As :meth:`stop` (a layer is never cut: its offset would jump)."""
        self.stop()

    def __repr__(self) -> str:
        return f"Layer({self.id}, {'done' if self.id in self.robot._reports else 'running'})"


class LiveRobot:
    """A robot under a real-time loop of its own: see the module docstring. Use
    :func:`connect` to make one, as a context manager (leaving it stops smoothly and holds, or
    turns torque off with ``torque_off_at_exit``)."""

    def __init__(
        self,
        robot: Robot,
        port: str | None,
        rate_hz: float,
        torque_off_at_exit: bool,
        log: str | Path | None,
        read_every: int | None,
        emulator_args: list[str] | None,
        log_header: list[str] | None = None,
        realtime: bool = True,
    ) -> None:
        self.robot, self.rate_hz = robot, rate_hz
        self.limits: JointLimits = robot.limits()
        self.names = robot.names
        self._torque_off = torque_off_at_exit
        self._description: Any = None  # the robot's URDF, parsed when a place is first asked
        self._tracked: dict[str, float] = {}  # the last solve of track(), where the next starts
        self.last_line: Any = None  # the last move_linear's line (motionkit.cartesian.StraightLine)
        self._reports: dict[int, MoveReport] = {}
        self._cues: dict[int, Any] = {}  # move id -> the sound started with it (motionkit.audio.Cue)
        self._fault: MotionkitError | None = None
        self._closed: Any = None  # the player's report, once the loop has ended
        self._gone = False  # the loop's end of the pipe is closed
        self._next_id = 0
        self._layout = SharedLayout(self.limits.joints)
        self._memory = shared_memory.SharedMemory(create=True, size=8 * self._layout.size)
        self._shared = np.ndarray((self._layout.size,), dtype=np.float64, buffer=self._memory.buf)
        self._shared[:] = 0.0
        mine, theirs = socket.socketpair()
        # a process of its own, started as a program (not by multiprocessing, which would run the
        # script's own file again in it where the script has no __main__ guard)
        command = [sys.executable, "-m", "motionkit.live_server", str(theirs.fileno()), self._memory.name]
        self._process = subprocess.Popen(command, pass_fds=(theirs.fileno(),))
        theirs.close()
        self._conn = Connection(mine.detach())
        # a script that never closes the robot still stops it smoothly when the interpreter exits
        self._finalizer = weakref.finalize(self, _shutdown, self._process, self._conn, self._memory)
        log_path = None if log is None else str(log)
        start = Start(robot, port, rate_hz, read_every, log_path, log_header, list(emulator_args or []), realtime)
        with contextlib.suppress(BrokenPipeError, OSError):
            self._conn.send(start)
        ready: Reply | None = None
        deadline = time.monotonic() + _READY_TIMEOUT_S
        while ready is None and time.monotonic() < deadline and self._process.poll() is None:
            ready = self._receive(0.1)
        ready = ready or self._receive(0.0)
        if not isinstance(ready, Ready):
            self._finalizer()
            if isinstance(ready, Failed):
                raise ready.error
            raise MotionkitError("the live robot's loop did not start (it ended, or took over a minute)")
        self.port = ready.port
        self.notes: tuple[str, ...] = tuple(ready.notes)  # what opening the bus had to say (a slow adapter)
        self.read_every: int = ready.read_every  # the servos are read every so many cycles
        self.scheduling: str = ready.scheduling  # how the OS schedules the loop
        self._ready_s = time.monotonic()

    # --------------------------------------------------------------------- the script's side
    def goto(
        self,
        positions_rad: Mapping[str, float] | ArrayLike | None = None,
        *,
        pose_deg: Mapping[str, float] | ArrayLike | None = None,
        duration_s: float | None = None,
        ease: str = "minjerk",
        queue: bool = False,
        strict: bool = False,
        amount: float | None = None,
        link: str | None = None,
        xyz_m: ArrayLike | None = None,
        rpy_deg: ArrayLike | None = None,
        joints: Sequence[str] | None = None,
    ) -> Move:
        """Move to a pose (radians, by joint name or a full array; or ``pose_deg``, degrees);
        joints not named keep their target. Or to a place: ``link`` (of the robot's URDF) at
        ``xyz_m`` (metres, the URDF's root frame), optionally in the orientation ``rpy_deg``,
        the joints that move it (or ``joints``) solved from the present commanded pose (see
        :meth:`place`). ``duration_s``: that long with the ``ease`` curve
        (stretched where it would break a limit: the report says so; with ``strict``, refused
        instead: ``wait`` raises LimitError saying what the limits need); None: as fast as the
        limits allow. ``amount``: the cartoon ease's anticipation and overshoot, a fraction of
        the move (0..0.5; default 0.08). Returns at once; replaces the move under way from the
        present commanded state, or with ``queue`` runs after it. Bad arguments raise
        InputError, a target outside a joint's limits LimitError."""
        from motionkit.eases import EASES

        if ease not in EASES:
            raise InputError(f"unknown ease {ease!r}; choose one of {', '.join(EASES)}")
        if amount is not None:
            number = isinstance(amount, int | float) and not isinstance(amount, bool)
            if ease != "cartoon" or not (number and 0.0 <= amount <= 0.5):
                raise InputError(f"amount is the cartoon ease's, a fraction of the move in 0..0.5; got {amount!r}")
        if duration_s is not None:
            good = isinstance(duration_s, int | float) and not isinstance(duration_s, bool)
            if not (good and 0 < duration_s <= _LONGEST_MOVE_S):
                raise InputError(
                    f"duration_s must be a number of seconds in (0, {_LONGEST_MOVE_S:g}], got {duration_s!r}"
                )
            duration_s = float(duration_s)
        if link is not None:
            if positions_rad is not None or pose_deg is not None:
                raise InputError("give a pose (positions_rad or pose_deg) or a place (link and xyz_m), not both")
            positions_rad = self.place(link, xyz_m, rpy_deg=rpy_deg, joints=joints)
        elif xyz_m is not None or rpy_deg is not None or joints is not None:
            raise InputError("xyz_m, rpy_deg and joints place a link: give link too")
        target = self._pose(positions_rad, pose_deg)
        move = self._new_move()
        self._send(Goto(move.id, target, duration_s, ease, bool(queue), bool(strict), amount))
        return move

    def place(
        self,
        link: str,
        xyz_m: ArrayLike | None = None,
        *,
        rpy_deg: ArrayLike | None = None,
        axis: ArrayLike | None = None,
        look_at_m: ArrayLike | None = None,
        direction: ArrayLike | None = None,
        joints: Sequence[str] | None = None,
    ) -> dict[str, float]:
        """The joint angles (radians, by name) that put ``link`` of the robot's URDF at ``xyz_m``
        (metres, the URDF's root frame), optionally in the orientation ``rpy_deg``, or point its
        ``axis`` (in its own frame) at ``look_at_m`` or along ``direction``: the joints that move
        the link (or ``joints``), solved by inverse kinematics from the present commanded pose
        within their limits (:func:`motionkit.kinematics.inverse`). Nothing moves. InputError where the place is
        out of reach, saying by how much."""
        from motionkit.cartesian import solve_place, target_of

        present = dict(zip(self.names, self.state().positions_rad.tolist(), strict=True))
        target = target_of(link, xyz_m, rpy_deg, axis, look_at_m, direction)
        return solve_place(self._urdf(), self.robot, present, target, joints)

    def look_at(
        self,
        xyz_m: ArrayLike,
        link: str = "head",
        axis: ArrayLike = (1.0, 0.0, 0.0),
        *,
        duration_s: float | None = None,
        ease: str = "minjerk",
        queue: bool = False,
        joints: Sequence[str] | None = None,
    ) -> Move:
        """Turn ``link`` so its ``axis`` (its own frame: x, forward, by default) points at the
        point ``xyz_m``: a :meth:`goto` of the joints that move it (as fast as the limits allow,
        or over ``duration_s`` with ``ease``)."""
        pose = self.place(link, axis=axis, look_at_m=xyz_m, joints=joints)
        return self.goto(pose, duration_s=duration_s, ease=ease, queue=queue)

    def track(
        self,
        xyz_m: ArrayLike,
        link: str = "head",
        axis: ArrayLike = (1.0, 0.0, 0.0),
        *,
        look: bool = True,
        joints: Sequence[str] | None = None,
    ) -> None:
        """:meth:`set_target` for a tracker (call it at 50-100 Hz): ``link``'s ``axis`` pointed
        at ``xyz_m`` (``look``), or the link's origin put there (``look=False``), each solve
        started from the last one so the joints follow the point on one branch."""
        from motionkit.cartesian import solve_place, target_of

        seed = dict(zip(self.names, self.state().positions_rad.tolist(), strict=True))
        seed.update(self._tracked)
        target = target_of(link, None, None, axis, xyz_m, None) if look else target_of(link, xyz_m)
        pose = solve_place(self._urdf(), self.robot, seed, target, joints)
        self._tracked = pose
        self._send(Target(self._pose(pose, None)))

    def move_linear(
        self,
        link: str,
        xyz_m: ArrayLike,
        speed_m_s: float,
        *,
        joints: Sequence[str] | None = None,
        hold_orientation: bool = False,
    ) -> Move:
        """Carry ``link`` from where the robot stands to ``xyz_m`` along a straight line in
        space, at ``speed_m_s`` at most (rest to rest), within 0.5 mm of the line and within
        every joint limit (proven before it starts: slowed where the limits need it), keeping
        its orientation with ``hold_orientation``: a play of the joint curve
        (:func:`motionkit.cartesian.straight_line`; ``last_line`` keeps its figures). The robot
        should be at rest: a move under way is blended into the line's start, off the line."""
        from motionkit.cartesian import straight_line

        present = dict(zip(self.names, self.state().positions_rad.tolist(), strict=True))
        line = straight_line(
            self._urdf(), self.robot, present, link, xyz_m, speed_m_s, self.limits, joints, hold_orientation
        )
        self.last_line = line
        return self.play(line.motion)

    def _urdf(self) -> Any:
        if self._description is None:
            from motionkit.cartesian import description_of

            self._description = description_of(self.robot)
        return self._description

    def play(
        self,
        motion: str | Path | Playable | JointCurve,
        *,
        loops: int | None = 1,
        queue: bool = False,
        speed: float = 1.0,
        start_s: float = 0.0,
        start_at: float | None = None,
        audio: Any = None,
    ) -> Move:
        """Play a motion (a file, a loaded motion, or a :class:`~motionkit.curve.JointCurve`:
        a curve with the names of its joints): blended in from the present commanded state,
        never a jump. Each column drives the joint it names; the joints it does not name hold
        their present target. ``loops=None``: forever (until a newer move or ``cancel``).
        ``start_s`` starts it that far in (a loop turned to begin there), ``speed`` plays it
        that many times as fast (0.01..100); the result is proven within the limits before
        anything moves (LimitError naming the breach otherwise). ``start_at`` (a wall-clock
        time, ``time.time()``'s seconds) begins it then: its first pose reached ahead and waited
        in (a motion that starts moving is reached exactly then), so several robots, processes
        or a sound cue start together; refused (``wait`` raises LimitError) where the limits
        cannot reach it by then. ``audio`` (a WAV file, or a :class:`motionkit.audio.Cue`)
        starts with the motion (at ``start_at``, or half a second from now), and stops if the
        play ends other than completed; ``move.cue`` is it. Returns at once."""
        named = self._curve(motion, speed, start_s)
        check_loops(named.curve.periodic, loops)
        cue = None
        if audio is not None:
            from motionkit.audio import Cue

            cue = audio if isinstance(audio, Cue) else Cue(audio)
            if start_at is None:
                start_at = time.time() + _CUE_LEAD_S
        begin = None if start_at is None else _monotonic_of(start_at)
        move = self._new_move()
        self._send(Play(move.id, named, loops, bool(queue), begin))
        if cue is not None and begin is not None:
            self._cues[move.id] = cue
            cue.start_at(begin)
        move.cue = cue
        return move

    def pause(self) -> Move:
        """The motion playing comes to rest smoothly where it is and waits there (its own move
        does not end); the pause's move ends at rest. Moves queued behind it wait too."""
        move = self._new_move()
        self._send(Pause(move.id))
        return move

    def resume(self) -> Move:
        """The paused motion goes on from where it paused: a move from where the robot is onto
        the motion's state there (position, velocity and acceleration), then its own timing on.
        The resume's move ends once back on the motion."""
        move = self._new_move()
        self._send(Resume(move.id))
        return move

    def seek(self, t_s: float) -> Move:
        """Take the motion playing ``t_s`` into it (seconds into the play, as ``progress()``
        counts) with a move, never a jump: playing, onto its state there and on from there;
        paused, to its pose there at rest, still paused. Refused (``wait`` raises LimitError)
        where nothing plays or ``t_s`` is past the play's end."""
        at = real(t_s, "t_s")
        if not (math.isfinite(at) and at >= 0.0):
            raise InputError(f"t_s must be a finite number of seconds >= 0, got {t_s!r}")
        move = self._new_move()
        self._send(Seek(move.id, at))
        return move

    def layer(
        self,
        motion: str | Path | Playable | JointCurve,
        *,
        weight: float = 1.0,
        mask: Sequence[str] | None = None,
        fade_in_s: float = 0.5,
    ) -> Layer:
        """Add a motion on top of whatever the robot does (a breath under a look-around, a nod
        on a walk): each cycle its angles times the weight are added to the goals of the joints
        it names (``mask``: only these). The weight fades in from 0 over ``fade_in_s`` (eased,
        so the sum stays C2). A loop (an :func:`~motionkit.compose.oscillator`, say) runs until
        faded out; a one-shot plays once, ends at rest, and holds its last offset until faded
        out (or is over at its end if that offset is 0). Proven before it starts: the moves on
        the timeline and every layer, each at its peak, within the limits (``wait`` raises
        LimitError naming the joint and the amounts otherwise); moves planned while layers run
        keep within what the layers leave. A stop to rest ends every layer. Returns at once."""
        from motionkit.compose import as_joint_curve
        from motionkit.layers import SHORTEST_FADE_S
        from motionkit.profiles import load_motion

        if isinstance(motion, str | Path):
            motion = load_motion(motion)
        try:
            named = as_joint_curve(motion)
        except InputError:
            raise InputError(
                "a layer is a motion file, a loaded motion, or motionkit.JointCurve(curve, joints=(...))"
            ) from None
        stray = next((n for n in named.joints if n not in self.names), None)
        if stray is not None:
            raise InputError(f"the layer moves joint {stray!r}; the joints are {', '.join(self.names)}")
        if mask is not None:
            keep = [str(m) for m in mask]
            unknown = [m for m in keep if m not in named.joints]
            if unknown or not keep:
                raise InputError(f"mask must name joints the layer drives ({', '.join(named.joints)}), got {mask!r}")
            columns = [named.joints.index(m) for m in keep]
            curve = named.curve
            named = JointCurve(
                type(curve)(curve.breakpoints_s, curve.coeffs[:, :, columns], curve.periodic), tuple(keep)
            )
        w = real(weight, "weight")
        fade = real(fade_in_s, "fade_in_s")
        if not math.isfinite(w):
            raise InputError(f"weight must be finite, got {weight!r}")
        if not (math.isfinite(fade) and SHORTEST_FADE_S <= fade <= _LONGEST_MOVE_S):
            raise InputError(
                f"fade_in_s must be a number of seconds in {SHORTEST_FADE_S:g}..{_LONGEST_MOVE_S:g}, got {fade_in_s!r}"
            )
        move = self._new_move()
        self._send(LayerStart(move.id, named, w, fade))
        return Layer(self, move.id)

    def _layer_change(self, layer_id: int, weight: float, over_s: float | None, end: bool) -> Move:
        from motionkit.layers import SHORTEST_FADE_S

        w = real(weight, "weight")
        if not math.isfinite(w):
            raise InputError(f"weight must be finite, got {weight!r}")
        if over_s is not None:
            over = real(over_s, "over_s")
            if not (math.isfinite(over) and SHORTEST_FADE_S <= over <= _LONGEST_MOVE_S):
                raise InputError(
                    f"over_s must be None or seconds in {SHORTEST_FADE_S:g}..{_LONGEST_MOVE_S:g}, got {over_s!r}"
                )
            over_s = over
        move = self._new_move()
        self._send(LayerChange(layer_id, move.id, w, over_s, end))
        return move

    def record(self, rate_hz: float = 50.0, measured: bool = False) -> LiveRecording:
        """A recording of the session, as a context manager: every ``1/rate_hz`` the commanded
        positions (or, with ``measured``, the last measured ones) until the block ends; then
        :meth:`LiveRecording.save` writes them as a motion file, keyframes reduced to a stated
        error. Read from the shared state beside the script: it costs the loop nothing."""
        pace = real(rate_hz, "rate_hz")
        if not (math.isfinite(pace) and 1.0 <= pace <= 1000.0):
            raise InputError(f"rate_hz must be within 1..1000, got {rate_hz!r}")
        self._check()
        return LiveRecording(self, pace, bool(measured))

    def set_target(self, positions_rad: Mapping[str, float] | ArrayLike | None = None, *, pose_deg: Any = None) -> None:
        """A new target to go to as fast as the limits allow, from the present commanded state:
        for a joystick or a tracker, at any rate (each call replans)."""
        self._send(Target(self._pose(positions_rad, pose_deg)))

    def stop(self, timeout_s: float = _CLOSE_TIMEOUT_S) -> MoveReport:
        """Stop smoothly to rest (every move, queued ones too) and return once at rest."""
        move = self._new_move()
        self._send(Stop(move.id))
        return move.wait(timeout_s)

    def state(self) -> LiveState:
        """The commanded state of the last goal sent, and the last measured positions."""
        self._check()
        shared = self._shared_state()
        return LiveState(
            shared.t_s,
            shared.positions_rad,
            shared.velocities_rad_s,
            shared.accelerations_rad_s2,
            shared.measured_positions_rad,
            shared.rate_hz,
            self.scheduling,
        )

    def progress(self) -> tuple[float, float, int, int]:
        """Time into the motion being played (s), the worst tracking error so far (rad), the
        loop's cycles and the deadlines it missed: for a progress line."""
        shared = self._shared_state()
        return shared.motion_s, shared.worst_tracking_rad, shared.cycles, shared.missed

    @property
    def report(self) -> Any:
        """The player's report (PlayReport: loop timing, tracking, gaps) once closed, else None."""
        return self._closed

    def close(self) -> None:
        """Stop smoothly, hold (or torque off), close the bus, end the loop's process."""
        self._silence()
        if self._process.poll() is None and self._closed is None:
            with contextlib.suppress(BrokenPipeError, OSError):
                self._conn.send(Close(self._torque_off))
            deadline = time.monotonic() + _CLOSE_TIMEOUT_S
            while self._closed is None and time.monotonic() < deadline and self._process.poll() is None:
                self._pump(0.1)
        if self._closed is None:  # a loop that ended by itself (a fault) said so before it went
            self._pump(0.0)
        self._finalizer()

    def __enter__(self) -> LiveRobot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -------------------------------------------------------------------------- private
    def _new_move(self) -> Move:
        self._check()
        self._next_id += 1
        return Move(self, self._next_id)

    def _pose(self, positions_rad: Any, pose_deg: Any) -> FloatArray:
        """A target pose, radians, from a mapping or an array (either unit), checked: (joints,),
        NaN for each joint not named (the loop holds it at its present target)."""
        if (positions_rad is None) == (pose_deg is None):
            raise InputError("give the target as positions_rad or as pose_deg (one of them)")
        key, given, scale = (
            ("positions_rad", positions_rad, 1.0) if pose_deg is None else ("pose_deg", pose_deg, math.pi / 180.0)
        )
        target = np.full(len(self.names), np.nan)
        named = np.zeros(len(self.names), dtype=bool)
        if isinstance(given, Mapping):
            for name, value in given.items():
                if name not in self.names:
                    raise InputError(f"no joint {name!r}; the joints are {', '.join(self.names)}")
                if not isinstance(value, int | float | np.number) or isinstance(value, bool):
                    raise InputError(f"{key} of {name} must be a number, got {value!r}")
                j = self.names.index(name)
                target[j], named[j] = float(value) * scale, True
        else:
            try:
                array = np.asarray(given, dtype=np.float64) * scale
            except (TypeError, ValueError):
                raise InputError(f"{key} must be numbers, one per joint ({', '.join(self.names)})") from None
            if array.shape != target.shape:
                raise InputError(
                    f"a pose needs {target.size} angles, one per joint ({', '.join(self.names)}); got {array.size}"
                )
            target, named = array, np.ones(target.size, dtype=bool)
        if np.any(named & ~np.isfinite(target)):
            j = int(np.flatnonzero(named & ~np.isfinite(target))[0])
            raise InputError(f"{key} of {self.names[j]} must be finite, got {target[j] / scale!r}")
        with np.errstate(invalid="ignore"):
            inside = (target >= self.limits.min_rad) & (target <= self.limits.max_rad)
        bad = np.flatnonzero(named & ~inside)
        if bad.size:
            j = int(bad[0])
            raise LimitError(
                f"the target of joint {self.names[j]}, {math.degrees(target[j]):.2f} deg, is outside its limits "
                f"{math.degrees(self.limits.min_rad[j]):.1f}..{math.degrees(self.limits.max_rad[j]):.1f} deg"
            )
        return target

    def _curve(
        self, motion: str | Path | Playable | JointCurve, speed: float = 1.0, start_s: float = 0.0
    ) -> JointCurve:
        """The motion with the names of its joints, each a joint of this robot, from ``start_s``
        at ``speed``, proven within their limits."""
        from motionkit.compose import starting_at, time_scale
        from motionkit.profiles import load_motion

        pace = real(speed, "speed")
        if not (math.isfinite(pace) and 0.01 <= pace <= 100.0):
            raise InputError(f"speed must be within 0.01..100, got {speed!r}")

        if isinstance(motion, str | Path):
            motion = load_motion(motion)
        if isinstance(motion, Playable):
            motion = motion.named()
        if not isinstance(motion, JointCurve):
            raise InputError(
                "a curve without joint names cannot reach a robot: play a motion file, a loaded motion, "
                "or motionkit.JointCurve(curve, joints=(...)) naming the joint of each column"
            )
        stray = next((n for n in motion.joints if n not in self.names), None)
        if stray is not None:
            raise InputError(f"the motion moves joint {stray!r}; the joints are {', '.join(self.names)}")
        start = real(start_s, "start_s")
        if start != 0.0:
            motion = starting_at(motion, start)
        if pace != 1.0:
            motion = time_scale(motion, 1.0 / pace)
        report = check_limits(motion.curve, self.limits.select(motion.joints))
        if not report.ok:
            at = f" at speed {pace:g}" if pace != 1.0 else ""
            raise LimitError(f"the motion breaks the robot's limits{at}: {report.violations[0]}")
        return motion

    def _send(self, message: Command) -> None:
        self._check()
        try:
            self._conn.send(message)
        except (BrokenPipeError, OSError):
            self._gone = True
            self._check()
            raise PlayError("the live robot's loop has ended") from None

    def _shared_state(self) -> SharedState:
        """The state the loop last published. A loop that dies, or is stopped, in the middle of
        writing it leaves it half written: rather than wait on it for ever, that is said as
        the loop's death, or, after STALE_S, as a loop that does not run (DESIGN.md, invariant 8)."""
        since = time.monotonic()
        while True:
            state = self._layout.read(self._shared, patience_s=0.05)
            if state is not None:
                return state
            code = self._process.poll()
            if code is not None:
                how = f"killed by {signal.Signals(-code).name}" if code < 0 else f"exit code {code}"
                raise PlayError(
                    f"the live robot's loop process died ({how}) while publishing its state; its servos' "
                    "watchdog stops them where they are"
                )
            if time.monotonic() - since > STALE_S:
                raise PlayError(
                    f"the live robot's loop has been stopped for {STALE_S:g} s in the middle of publishing its state "
                    "(its process is stopped, or the machine starves it of the CPU); its servos' watchdog stops "
                    "them where they are"
                )

    def _check(self) -> None:
        """Take in what the loop said; raise its fault, or why it cannot be talked to: closed,
        dead (its process ended), or not running (it has published nothing for STALE_S)."""
        self._pump(0.0)
        if self._fault is not None:
            raise self._fault
        if self._closed is not None:
            raise MotionkitError(f"the live robot is closed ({self._closed.message})")
        code = self._process.poll()
        if code is not None:
            self._pump(0.0)  # what it said before it ended comes first
            if self._fault is not None:
                raise self._fault
            if self._closed is not None:  # it reported, then ended: closed, not dead
                raise MotionkitError(f"the live robot is closed ({self._closed.message})")
            how = f"killed by {signal.Signals(-code).name}" if code < 0 else f"exit code {code}"
            raise PlayError(
                f"the live robot's loop process died ({how}); its servos' watchdog stops them where they are"
            )
        published = self._shared_state().published_s if self._layout.published(self._shared) else 0.0
        quiet = time.monotonic() - max(published, self._ready_s)
        if quiet > STALE_S:
            raise PlayError(
                f"the live robot's loop has not run for {quiet:.1f} s (its process is stopped, or the machine "
                "starves it of the CPU); its servos' watchdog stops them where they are"
            )

    def _wait(self, move_id: int, timeout_s: float | None) -> MoveReport:
        deadline = math.inf if timeout_s is None else time.monotonic() + timeout_s
        while move_id not in self._reports:
            self._check()
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"move {move_id} still running after {timeout_s:g} s")
            if self._gone:  # nothing more can come: wait on the process itself
                with contextlib.suppress(subprocess.TimeoutExpired):
                    self._process.wait(min(left, 0.1))
            else:
                self._pump(min(left, 0.1))
        report = self._reports[move_id]
        if report.outcome == Outcome.FAULT and self._fault is not None:
            raise self._fault
        if report.outcome == Outcome.REFUSED:
            raise LimitError(report.message)
        return report

    def _silence(self) -> None:
        """Every sound started with a play still running, stopped."""
        for cue in self._cues.values():
            cue.stop()
        self._cues.clear()

    def _pump(self, wait_s: float) -> None:
        """Take in what the loop said (waiting up to ``wait_s`` for the first)."""
        message = self._receive(wait_s)
        while message is not None:
            if isinstance(message, Ended):
                self._reports[message.move_id] = message.report
                cue = self._cues.pop(message.move_id, None)
                if cue is not None and message.report.outcome != "completed":
                    cue.stop()  # the motion did not run to its end: nor does its sound
            elif isinstance(message, Fault):
                self._fault = message.error
                self._silence()
            elif isinstance(message, Closed):
                self._closed = message.report
                self._silence()
            message = self._receive(0.0)

    def _receive(self, wait_s: float) -> Reply | None:
        if self._gone:
            return None
        try:
            if self._conn.poll(wait_s):
                received: Reply = self._conn.recv()
                return received
        except (EOFError, OSError):
            self._gone = True
        return None


def _shutdown(process: subprocess.Popen[bytes], conn: Connection, memory: shared_memory.SharedMemory) -> None:
    """End the loop's process (asking it to stop smoothly first, if it still runs) and let go
    of the pipe and the shared memory."""
    if process.poll() is None:
        with contextlib.suppress(BrokenPipeError, OSError):
            conn.send(Close(False))
    try:
        process.wait(_CLOSE_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    conn.close()
    memory.close()
    with contextlib.suppress(FileNotFoundError):
        memory.unlink()


_LONGEST_WAIT_S = 86400.0  # a start time at most a day ahead
_CUE_LEAD_S = 0.5  # a play with a sound and no start time starts this far ahead (time to plan)


def _monotonic_of(start_at: float) -> float:
    """A wall-clock time (``time.time()``) as the loop's clock (``time.monotonic()``) has it;
    InputError for one past, or more than a day ahead."""
    at = real(start_at, "start_at")
    wall, mono = time.time(), time.monotonic()
    if not (math.isfinite(at) and wall <= at <= wall + _LONGEST_WAIT_S):
        raise InputError(f"start_at must be a wall-clock time (time.time()) from now to a day ahead, got {start_at!r}")
    return mono + (at - wall)


def connect(
    robot: str | Path | Robot,
    port: str | None = None,
    *,
    rate_hz: float = 100.0,
    torque_off_at_exit: bool = False,
    log: str | Path | None = None,
    read_every: int | None = None,
    emulator_args: list[str] | None = None,
    log_header: list[str] | None = None,
    realtime: bool = True,
) -> LiveRobot:
    """A live robot: its real-time loop started, holding where the robot stands.

    ``robot``: a robot.toml path or a loaded :class:`~motionkit.profiles.robot.Robot`.
    ``port``: None for the built-in emulated chain; ``"sim"`` for the servo model in real time;
    else a serial port (``/dev/ttyUSB0``). ``log``: the player's telemetry CSV.
    ``emulator_args``: for the emulated chain, extra ``motionkit emulate`` arguments (faults,
    ``--trace FILE``). ``log_header``: lines for the top of the log. ``realtime``: the loop
    process (and the emulated chain) ask the OS for real-time scheduling, SCHED_FIFO at a modest
    priority with memory locked, where it permits it (Linux, root or CAP_SYS_NICE), as
    ros2_control's controller manager does; ``state().scheduling`` says what they got. Raises what opening the
    bus raises (:class:`CommError` for a port that does not answer, :class:`BusError` for a wrong
    servo, PlayError for a joint outside its limits).
    """
    from motionkit.profiles import load_robot

    good = isinstance(rate_hz, int | float) and not isinstance(rate_hz, bool)
    if not (good and math.isfinite(rate_hz) and 0 < rate_hz <= 10_000):
        raise InputError(f"rate_hz must be a positive number of hertz, got {rate_hz!r}")
    loaded = robot if isinstance(robot, Robot) else load_robot(robot)
    return LiveRobot(loaded, port, rate_hz, torque_off_at_exit, log, read_every, emulator_args, log_header, realtime)


__all__ = ["Layer", "LiveRobot", "LiveState", "Move", "MoveReport", "connect"]
