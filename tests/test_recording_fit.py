"""How a live recording is saved (motionkit.live.fit_recording), without a robot: samples of a
chain of time-optimal moves, each cut short by the next, taken at a loop's uneven times."""

from __future__ import annotations

import math

import numpy as np
import pytest

import motionkit as mk
from motionkit.families import interpolate
from motionkit.live import fit_recording
from motionkit.moves import JointState, MoveGenerator
from tests.paths import PAN_TILT

TOLERANCE = math.radians(0.5)


def session(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, mk.JointLimits]:
    """What a recording of the commanded state holds: times 9.5..20 ms apart (a loop on a busy
    machine), positions, velocities and accelerations, of four moves each begun from where the
    last one was cut off."""
    limits = mk.load_robot(PAN_TILT).limits()
    generator = MoveGenerator(limits)
    rng = np.random.default_rng(seed)
    state, start = JointState.at_rest(np.zeros(2)), 0.0
    rows: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
    for move in range(4):
        curve = generator.move(state, JointState.at_rest(rng.uniform(0.8 * limits.min_rad, 0.8 * limits.max_rad)))
        assert curve is not None
        cut = curve.duration_s * (rng.uniform(0.4, 1.0) if move < 3 else 1.0)
        local = 0.0
        while local < cut:
            p, v, a = (values[0] for values in curve.evaluate([local], (0, 1, 2)))
            rows.append((start + local, p, v, a))
            local += rng.uniform(0.0095, 0.0201)
        p, v, a = (values[0] for values in curve.evaluate([cut], (0, 1, 2)))
        state, start = JointState(p, v, a), start + cut
    t = np.array([r[0] for r in rows])
    return t, *(np.array([r[k] for r in rows]) for k in (1, 2, 3)), limits  # type: ignore[return-value]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_commanded_recording_is_saved_as_quintic_keys_that_follow_it_within_the_tolerance(seed: int) -> None:
    t, p, v, a, limits = session(seed)
    fit = fit_recording(t, p, limits, TOLERANCE, "quintic", (v, a))
    assert fit.method == "quintic" and fit.rates is not None
    assert 2 <= fit.kept.size < t.size
    kept = fit.kept
    curve = interpolate(
        t[kept] * fit.stretched_by,
        p[kept],
        "quintic",
        velocities_rad_s=v[kept] / fit.stretched_by,
        accelerations_rad_s2=a[kept] / fit.stretched_by**2,
    )
    assert mk.check_limits(curve, limits).ok
    assert np.abs(curve(t * fit.stretched_by) - p).max() <= TOLERANCE
    # the commanded rates make a curve that follows the session: slowed far less than a natural
    # spline through the same samples must be (which rounds the moves' corners)
    natural = fit_recording(t, p, limits, TOLERANCE, "natural")
    assert 1.0 <= fit.stretched_by < 1.01 and fit.stretched_by < natural.stretched_by


def session_with_gaps(seed: int, gaps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[int]]:
    """A recording of a session whose loop had ``gaps`` gaps in its goals: each time the
    commanded state stops dead where it was (taken at rest), the samples pause for the gap
    (60-200 ms), and the next move begins from rest; with the samples a gap came before."""
    limits = mk.load_robot(PAN_TILT).limits()
    generator = MoveGenerator(limits)
    rng = np.random.default_rng(seed)
    state, start = JointState.at_rest(np.zeros(2)), 0.0
    rows: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
    before: list[int] = []
    for move in range(gaps + 1):
        curve = generator.move(state, JointState.at_rest(rng.uniform(0.8 * limits.min_rad, 0.8 * limits.max_rad)))
        assert curve is not None
        cut = curve.duration_s * (rng.uniform(0.3, 0.7) if move < gaps else 1.0)
        local = 0.0
        while local < cut:
            p, v, a = (values[0] for values in curve.evaluate([local], (0, 1, 2)))
            rows.append((start + local, p, v, a))
            local += rng.uniform(0.0095, 0.0201)
        p = curve.evaluate([cut], (0,))[0, 0]
        state, start = JointState.at_rest(p), start + cut + rng.uniform(0.06, 0.2)  # stopped dead, then the gap
        before.append(len(rows))
    t = np.array([r[0] for r in rows])
    return t, *(np.array([r[k] for r in rows]) for k in (1, 2, 3)), before[:-1]  # type: ignore[return-value]


@pytest.mark.parametrize("seed", [4, 5])
def test_a_take_with_gaps_keeps_its_time_away_from_them(seed: int) -> None:
    """A stall stops the commanded state dead, which no curve within the limits does: the whole
    take was slowed 2.8-5 x for it. Now only the gaps get time (each said), and the take keeps
    the session's timing elsewhere: within 1 % of its length, beside the time the gaps took."""
    t, p, v, a, gaps = session_with_gaps(seed, 3)
    limits = mk.load_robot(PAN_TILT).limits()
    uniform = fit_recording(t, p, limits, TOLERANCE, "quintic", (v, a))  # not told of the gaps
    assert uniform.stretched_by > 1.5  # what a gap did to a take
    fit = fit_recording(t, p, limits, TOLERANCE, "quintic", (v, a), gaps)
    f = fit.stretched_by  # the quintic's own rounding of the moves' corners, as without gaps
    assert 1.0 <= f < 1.01 and fit.slowed and {at for at, _ in fit.slowed} <= set(t[gaps].tolist())
    given = sum(extra for _, extra in fit.slowed)
    assert given < 0.8 * len(gaps)  # a stop and a move back each: a fraction of a second
    span = (fit.times_s[-1] - fit.times_s[0]) * f
    assert abs(span - given * f - (t[-1] - t[0])) <= 0.01 * (t[-1] - t[0])  # its own time away from the gaps
    kept, ts, ps = fit.kept, fit.times_s * f, fit.poses_rad
    assert fit.rates is not None
    curve = interpolate(
        ts[kept],
        ps[kept],
        "quintic",
        velocities_rad_s=fit.rates[0][kept] / f,
        accelerations_rad_s2=fit.rates[1][kept] / f**2,
    )
    assert mk.check_limits(curve, limits).ok
    later = np.zeros(t.size)  # each of the session's samples, at its time in the take
    for at, extra in fit.slowed:
        later[t >= at] += extra
    assert np.abs(curve((t + later) * f) - p).max() <= TOLERANCE
