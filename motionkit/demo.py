"""``motionkit demo``: the engine, end to end, on a built-in hexapod tripod gait.

18 joints (coxa, femur, tibia on six legs); legs LF, RM, LB swing while RF, LM, RB push, then
the other way round. Limits are those of an XL430-W250 leg joint kept well inside the servo's
ratings (no-load speed 57 rpm = 342 deg/s at 12 V, ROBOTIS e-manual).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from motionkit.continuity import continuity_report
from motionkit.curve import FloatArray
from motionkit.errors import LimitError
from motionkit.families import METHODS, interpolate
from motionkit.limits import UNITS_DEG, JointLimits, check_limits
from motionkit.retime import fit_to_limits
from motionkit.stream import stream

LEGS = ("lf", "lm", "lb", "rf", "rm", "rb")
SWING_FIRST = {"lf", "rm", "lb"}
JOINT_NAMES = tuple(f"{part}_{leg}" for leg in LEGS for part in ("coxa", "femur", "tibia"))


def tripod_keyframes(period_s: float = 1.2) -> tuple[FloatArray, FloatArray, float]:
    """Times (4,), poses (4, 18) in radians, and the period: the gait as a loop."""
    # per keyframe, for the legs that swing first: coxa (fraction of 15 deg) and foot lifted?
    # the other tripod runs half a period behind
    coxa = {True: (1.0, 0.0, -1.0, 0.0), False: (-1.0, 0.0, 1.0, 0.0)}
    lifted = {True: (False, False, False, True), False: (False, True, False, False)}
    poses = np.zeros((4, len(JOINT_NAMES)))
    for leg_index, leg in enumerate(LEGS):
        first = leg in SWING_FIRST
        side = 1.0 if leg.startswith("l") else -1.0  # right coxae turn the other way
        for k in range(4):
            femur, tibia = (25.0, 50.0) if lifted[first][k] else (-10.0, 70.0)
            poses[k, 3 * leg_index : 3 * leg_index + 3] = (side * 15.0 * coxa[first][k], femur, tibia)
    times = np.arange(4) * period_s / 4
    return times, np.radians(poses), period_s


def tripod_limits() -> JointLimits:
    """Joint limits of the demo's built-in hexapod (coxa, femur, tibia on six legs)."""
    lo = np.radians(np.tile([-60.0, -90.0, -30.0], len(LEGS)))
    hi = np.radians(np.tile([60.0, 90.0, 120.0], len(LEGS)))
    joints = len(JOINT_NAMES)
    return JointLimits(
        min_rad=lo,
        max_rad=hi,
        max_velocity_rad_s=np.full(joints, np.radians(240.0)),
        max_acceleration_rad_s2=np.full(joints, np.radians(2000.0)),
        names=JOINT_NAMES,
    )


def run_demo(rate_hz: float, loops: int, echo: Callable[[str], None]) -> int:
    """Print the tour; return the exit code (0: every step did what it should)."""
    times, poses, period = tripod_keyframes()
    limits = tripod_limits()
    vmax, amax = np.degrees(limits.max_velocity_rad_s[0]), np.degrees(limits.max_acceleration_rad_s2[0])
    echo(f"hexapod tripod gait: {len(JOINT_NAMES)} joints, {times.size} keyframes, period {period} s")
    echo(f"limits: |v| <= {vmax:.0f} deg/s, |a| <= {amax:.0f} deg/s^2 (exact check, not sampled)\n")
    echo(f"{'method':24} {'class':6} {'peak |v| deg/s':>15} {'peak |a| deg/s^2':>17}  verdict")
    for method in METHODS:
        if method in {"lagrange", "hermite"}:  # no loops / needs velocities given
            continue
        curve = interpolate(times, poses, method, periodic=True, period_s=period)
        report = check_limits(curve, limits)
        v = np.degrees(report.max_abs_velocity_rad_s.max())
        a = np.degrees(report.max_abs_acceleration_rad_s2.max())
        verdict = "within limits" if report.ok else f"{len(report.violations)} violation(s)"
        echo(f"{method:24} {continuity_report(curve).label():6} {v:15.1f} {a:17.1f}  {verdict}")

    fast = period / 2
    echo(f"\nthe same gait in {fast} s, natural cubic:")
    quick = interpolate(times / 2, poses, "natural", periodic=True, period_s=fast)
    first = check_limits(quick, limits).violations
    for v in first[:3]:
        echo(
            f"  {v.joint}: {v.quantity} {np.degrees(v.value):.1f} {UNITS_DEG[v.quantity]} at t={v.t_s:.3f} s, "
            f"limit {np.degrees(v.limit):.0f}"
        )
    if len(first) > 3:
        echo(f"  ... and {len(first) - 3} more")
    try:
        result = fit_to_limits(times / 2, poses, limits, method="natural", periodic=True, period_s=fast)
    except LimitError as err:
        echo(f"cannot retime: {err}")
        return 1
    verdict = "passes" if result.report.ok else "FAILS"
    echo(f"fit_to_limits: period {result.duration_s:.4f} s; exact check {verdict}")
    echo(
        f"  for reference: uniform scaling {result.uniform_duration_s:.4f} s, lower bound {result.lower_bound_s:.4f} s"
    )

    start = time.perf_counter()
    points = list(stream(result.curve, rate_hz, loops=loops))
    elapsed = time.perf_counter() - start
    goals = np.stack([p.positions_rad for p in points])
    step_velocity = np.abs(np.diff(goals, axis=0)).max(axis=0) * rate_hz
    echo(
        f"\nstream: {len(points)} setpoints for {loops} loop(s) at {rate_hz:g} Hz in {elapsed * 1e3:.1f} ms "
        f"({elapsed / len(points) * 1e6:.2f} us each); fastest goal step "
        f"{np.degrees(step_velocity.max()):.1f} deg/s (limit {vmax:.0f})"
    )
    ok = result.report.ok and bool(np.all(step_velocity <= limits.max_velocity_rad_s * (1 + 1e-9)))
    return 0 if ok else 1
