"""Goals as the servos got them, judged against the limits: one judge for every test that plays
on the emulated chain (the player's, the live robot's)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import motionkit as mk

# The host's own scheduling may hold a goal up by this much between planning it and its bytes
# leaving: a process preempted on a busy machine (two busy cores beside the suite on this 2-core
# machine held goals up by up to 4.2 ms). A stall is longer, and the player treats it as a gap
# (over 10 ms): the servos are taken at rest, and this judge does not excuse it.
SCHEDULING_S = 0.005


def goal_writes(trace: Path) -> list[dict[str, object]]:
    """The Goal Position sync writes of playback: those after torque came on (the one before it
    sets each goal to where the servo is, so torque on holds it there)."""
    records = [json.loads(line) for line in trace.read_text(encoding="utf-8").splitlines()]
    writes = [r for r in records if r.get("instruction") == "sync_write"]
    on = next(i for i, r in enumerate(writes) if r["address"] == 64 and 1 in r["values"].values())
    assert writes[on - 1]["address"] == 116  # the hold, just before
    return [r for r in writes[on + 1 :] if r["address"] == 116]


def judge(trace: Path, log: Path, robot: mk.profiles.robot.Robot) -> int:
    """Every goal on the wire (the emulator's trace) within the limits; consecutive goals within
    the velocity limit by the time between their sends; three in a row within the acceleration
    limit by the times the goals were planned for, except across a gap (where the servos stood
    at the last goal, stopped by the stall, not by a goal); a tick of quantisation allowed.

    The time between two sends is taken as the longer of what the player saw (its log: when
    each write returned) and what the emulator saw (when it took each packet off the line: a
    stopped or busy emulator takes what came in all at once), plus ``SCHEDULING_S``. A goal
    planned before the host stalled and sent after it counts as sent late on both clocks.
    Returns the number of goals judged."""
    writes = goal_writes(trace)
    joints = robot.joints
    ticks = np.array([[w["values"][str(j.id)] for j in joints] for w in writes], dtype=np.float64)  # type: ignore[index]
    q = np.array([j.from_ticks(ticks[:, k]) for k, j in enumerate(joints)]).T
    rows = [r.split(",") for r in log.read_text(encoding="utf-8").splitlines() if r and not r.startswith("#")][1:]
    whole = [r for r in rows if len(r) == 4 + 2 * len(joints)][: len(writes)]
    assert len(whole) == len(writes), (len(whole), len(writes))  # one logged cycle per goal on the wire
    scheduled, written, planned = (np.array([float(r[k]) for r in whole]) for k in (1, 2, -1))
    arrived = np.array([w["t_s"] for w in writes], dtype=np.float64)
    interval = np.maximum(np.diff(written), np.diff(arrived))
    limits = robot.limits()
    rpt = joints[0].model.rad_per_tick
    assert np.all(q >= limits.min_rad - rpt) and np.all(q <= limits.max_rad + rpt)
    step = np.abs(np.diff(q, axis=0))
    room = limits.max_velocity_rad_s * (interval + SCHEDULING_S)[:, None] + rpt + 1e-9
    assert np.all(step <= room), _worst("step", step, room, planned)
    dt = np.diff(planned)[:, None]
    v = np.diff(q, axis=0) / dt
    a = 2 * np.diff(v, axis=0) / (planned[2:] - planned[:-2])[:, None]
    # each goal is off its curve by at most half a tick: that much on a second divided difference
    allowance = limits.max_acceleration_rad_s2 + 2 * (rpt / dt[:-1] + rpt / dt[1:]) / (dt[:-1] + dt[1:]) + 1e-9
    # a gap before a goal, as the player tells one: the line went without a goal for longer than
    # two periods (at least 10 ms), since the last write or inside it
    period = float(np.diff(scheduled).min())  # deadlines are k / rate: the least step is a period
    gap_s = max(2 * period, 0.010) * 0.999  # (the log rounds to microseconds)
    after_gap = (planned[1:] - written[:-1] > gap_s) | (written[:-1] - planned[:-1] > gap_s)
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
