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
