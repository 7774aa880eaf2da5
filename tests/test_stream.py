"""Setpoint streams: exact times, constant memory, agreement with sample()."""

from __future__ import annotations

import itertools
import tracemalloc

import numpy as np
import pytest

import motionkit as mk


def gait(joints: int = 18) -> mk.PiecewisePolynomial:
    rng = np.random.default_rng(5)
    times = np.linspace(0.0, 1.2, 7)[:-1]
    return mk.interpolate(times, rng.uniform(-0.5, 0.5, (6, joints)), "natural", periodic=True, period_s=1.2)


def test_a_million_setpoints_in_constant_memory_at_exact_times() -> None:
    curve = gait()
    rate = 500.0
    count = 1_000_000
    traced = 200_000  # memory traced over these (tracing every allocation costs 5 x the stream's time)
    tracemalloc.start()
    try:
        points = mk.stream(curve, rate, loops=None)
        for k, point in enumerate(itertools.islice(points, 20_000)):
            assert point.t_s == k / rate
        baseline, _ = tracemalloc.get_traced_memory()
        for k, point in enumerate(itertools.islice(points, traced), start=20_000):
            if point.t_s != k / rate:
                raise AssertionError(f"setpoint {k} at {point.t_s!r}, not {k / rate!r}")
        current, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert current - baseline < 256 * 1024, f"memory grew by {current - baseline} bytes"
    assert peak - baseline < 1024 * 1024
    for k, point in enumerate(itertools.islice(points, count - 20_000 - traced), start=20_000 + traced):
        if point.t_s != k / rate:  # and on to the millionth, each at its exact time
            raise AssertionError(f"setpoint {k} at {point.t_s!r}, not {k / rate!r}")
    assert k == count - 1


def test_stream_and_sample_agree_and_include_the_end() -> None:
    curve = gait(3)
    points = list(mk.stream(curve, 100.0, loops=2))
    arrays = mk.sample(curve, 100.0, loops=2)
    assert len(points) == arrays.t_s.size == 241  # 2.4 s at 100 Hz, both ends included
    assert points[-1].t_s == pytest.approx(2.4)
    assert np.allclose(points[-1].positions_rad, points[0].positions_rad)  # back where it started
    assert np.array_equal(np.stack([p.positions_rad for p in points]), arrays.positions_rad)
    assert np.array_equal(np.stack([p.velocities_rad_s for p in points]), arrays.velocities_rad_s)
    assert np.array_equal(np.stack([p.accelerations_rad_s2 for p in points]), arrays.accelerations_rad_s2)


def test_setpoints_are_frozen() -> None:
    point = next(mk.stream(gait(2), 50.0))
    with pytest.raises(AttributeError):
        point.t_s = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        point.positions_rad[0] = 1.0


def test_an_open_curve_streams_once_from_its_start() -> None:
    curve = mk.interpolate([2.0, 2.5, 3.0], [[0.0], [1.0], [0.0]], "clamped")
    points = list(mk.stream(curve, 10.0))
    assert [p.t_s for p in points] == [k / 10.0 for k in range(11)]
    assert points[0].positions_rad[0] == 0.0 and points[5].positions_rad[0] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="loops=3 needs a looping motion; this one plays once"):
        list(mk.stream(curve, 10.0, loops=3))
    with pytest.raises(ValueError, match="forever\\) needs a looping motion"):
        list(mk.stream(curve, 10.0, loops=None))
    with pytest.raises(ValueError, match=r"rate_hz is 0; allowed 1e-06..1e\+06 Hz"):
        list(mk.stream(curve, 0.0))
