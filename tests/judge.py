"""Goals as the servos got them, judged against the limits: one judge for every test that plays
on the emulated chain (the player's, the live robot's)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import motionkit as mk
from tests.registers import X

# The emulator's stamp of a packet may be this late against the host's write (its own scheduling).
STAMP_S = 0.002


def log_rows(text: str) -> list[list[str]]:
    """A cycle log's rows (``--log``'s CSV), each as its cells: its comments and header left out."""
    return [r.split(",") for r in text.splitlines() if r and not r.startswith("#")][1:]


def goal_writes(trace: Path, robot: mk.profiles.robot.Robot | None = None) -> list[dict[str, object]]:
    """The Goal Position sync writes of playback: those after torque came on (the one before it
    sets each goal to where the servo is, so torque on holds it there). The addresses are the
    robot's servos' (the X series' without a robot)."""
    table = robot.joints[0].model.control_table if robot is not None else {"Goal Position": (X["Goal Position"], 4)}
    goal, torque = table["Goal Position"][0], table.get("Torque Enable", (64, 1))[0]
    records = [json.loads(line) for line in trace.read_text(encoding="utf-8").splitlines()]
    writes = [r for r in records if r.get("instruction") == "sync_write"]
    on = next(i for i, r in enumerate(writes) if r["address"] == torque and 1 in r["values"].values())
    assert writes[on - 1]["address"] == goal  # the hold, just before
    return [r for r in writes[on + 1 :] if r["address"] == goal]


def judge(trace: Path, log: Path, robot: mk.profiles.robot.Robot) -> int:
    """Every goal on the wire (the emulator's trace) within the limits, and no jump:

    - A goal goes out within a gap's length of its planning unless the host stalled in between
      (a gap, as the player tells one: two periods, at least 10 ms). Two consecutive goals that
      both went out so are within the velocity limit over the time between their plannings (they
      are the curve at those times; the host's scheduling moves them by less than a gap).
    - Two goals of which one was held up longer (planned before a stall, sent after it) are
      within the velocity limit over the time between their sends: the longer of what the player
      saw (when each write returned) and what the emulator saw (when it took each packet off the
      line, ``STAMP_S`` late at most; a stopped emulator takes what came in all at once).
    - Across a gap the servos stood at the last goal: the next goal is at most a period's full
      speed away (a move back from rest, not the schedule's catching up).
    - Three in a row are within the acceleration limit by their planned times, except across a
      gap. A tick of quantisation is allowed throughout.

    Returns the number of goals judged."""
    writes = goal_writes(trace, robot)
    joints = robot.joints
    ticks = np.array([[w["values"][str(j.id)] for j in joints] for w in writes], dtype=np.float64)  # type: ignore[index]
    q = np.array([j.from_ticks(ticks[:, k]) for k, j in enumerate(joints)]).T
    rows = log_rows(log.read_text(encoding="utf-8"))
    whole = [r for r in rows if len(r) == 4 + 2 * len(joints)][: len(writes)]
    assert len(whole) == len(writes), (len(whole), len(writes))  # one logged cycle per goal on the wire
    scheduled, written, planned = (np.array([float(r[k]) for r in whole]) for k in (1, 2, -1))
    arrived = np.array([w["t_s"] for w in writes], dtype=np.float64)
    limits = robot.limits()
    rpt = max(j.model.rad_per_tick for j in joints)
    assert np.all(q >= limits.min_rad - rpt) and np.all(q <= limits.max_rad + rpt)
    period = float(np.diff(scheduled).min())  # deadlines are k / rate: the least step is a period
    gap_s = max(2 * period, 0.010) * 0.999  # (the log rounds to microseconds)
    held_up = written - planned > gap_s
    quiet = planned[1:] - written[:-1]  # the line's silence before each goal but the first
    after_gap = (quiet > gap_s) | held_up[:-1]
    sent = np.maximum(np.diff(written), np.diff(arrived)) + STAMP_S
    between = np.where(held_up[:-1] | held_up[1:], sent, np.diff(planned))
    # a silence within the log's rounding of the player's threshold may have been taken either
    # way: as no gap (the goals stayed on their curve) or as one (the servos at rest)
    borderline = (quiet > gap_s) & (quiet <= gap_s / 0.999 * 1.001) & ~held_up[:-1]
    between = np.where(after_gap, np.where(borderline, np.maximum(period, between), period), between)
    step = np.abs(np.diff(q, axis=0))
    room = limits.max_velocity_rad_s * between[:, None] + rpt + 1e-9
    assert np.all(step <= room), _worst("step", step, room, planned)
    dt = np.diff(planned)[:, None]
    v = np.diff(q, axis=0) / dt
    a = 2 * np.diff(v, axis=0) / (planned[2:] - planned[:-2])[:, None]
    # each goal is off its curve by at most half a tick: that much on a second divided difference
    allowance = limits.max_acceleration_rad_s2 + 2 * (rpt / dt[:-1] + rpt / dt[1:]) / (dt[:-1] + dt[1:]) + 1e-9
    steady = ~(after_gap[:-1] | after_gap[1:])[:, None]
    assert not np.any((np.abs(a) > allowance) & steady), _worst(
        "acceleration", np.where(steady, a, 0.0), allowance, planned[1:]
    )
    return len(writes)


def _worst(what: str, values: np.ndarray, limit: np.ndarray, t: np.ndarray) -> str:
    """Where a value is furthest beyond its limit, in words."""
    excess = np.abs(values) / limit
    i, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    bound = np.broadcast_to(limit, excess.shape)[i, j]
    return f"{what} at goal {i} (planned t={t[i]:.4f} s), joint {j}: {values[i, j]:.4g} against {bound:.4g}"
