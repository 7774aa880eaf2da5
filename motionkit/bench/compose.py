"""``motionkit bench compose``: five layers on the 18-joint tripod, composed into one exact curve
and proven, and that curve evaluated as a loop cycle would, beside the base alone and beside
evaluating the six curves apart and summing them each cycle; and the five run as a live robot
runs layers (each added to the base's state every cycle), beside the base's state alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from motionkit.bench.engine import best_of
from motionkit.bench.report import format_time, table, verdict
from motionkit.compose import Layer, as_joint_curve, compose, mirror, noise, oscillator
from motionkit.curve import JointCurve, PiecewisePolynomial
from motionkit.files import shipped
from motionkit.layers import LayerSum, LiveLayer, Peaks, eased_weight
from motionkit.limits import check_limits

PROOF_TARGET_S = 50e-3
CYCLE_TARGET_S = 50e-6


@dataclass(frozen=True)
class ComposeRow:
    """One workload: ours, a reference measured in the same run, the target where there is one."""

    name: str
    ours_s: float
    reference_name: str
    reference_s: float
    target_s: float | None

    @property
    def met(self) -> bool | None:
        return None if self.target_s is None else self.ours_s <= self.target_s


def workload() -> tuple[JointCurve, list[Layer], object]:
    """The shipped tripod (18 joints, a 1.2 s loop) and five looping layers: breathing on every
    joint, noise on the coxas, a faster sway of the femurs, noise on the tibias, and the mirrored
    tripod taking the tibias over at 30 %. Returns the base, the layers and the limits."""
    from motionkit.profiles import load_motion

    walk = load_motion(shipped("hexapod/tripod.toml"))
    base = as_joint_curve(walk)
    names = base.joints
    coxas = [n for n in names if n.startswith("coxa")]
    femurs = [n for n in names if n.startswith("femur")]
    tibias = [n for n in names if n.startswith("tibia")]
    period = base.curve.duration_s
    layers = [
        Layer(oscillator(names, math.radians(0.5), period), name="breathing"),
        Layer(noise(coxas, math.radians(1.0), period / 4, period, seed=1), name="coxa noise"),
        Layer(oscillator(femurs, math.radians(0.5), period / 3, math.pi / 2), name="femur sway"),
        Layer(noise(tibias, math.radians(0.5), period / 6, period, seed=2), name="tibia noise"),
        Layer(mirror(base, walk.robot.mirroring()), "override", 0.3, tibias, name="mirrored tibias"),
    ]
    return base, layers, walk.limits


def compose_rows(repeat: int = 20, cycles: int = 2000) -> list[ComposeRow]:
    """The proof (compose and check) and one cycle's evaluation, each the median of runs."""
    base, layers, limits = workload()

    def prove() -> None:
        composed = compose(base, layers)
        check_limits(composed.curve, limits)  # type: ignore[arg-type]

    def prove_base() -> None:
        check_limits(base.curve, limits)  # type: ignore[arg-type]

    composed = compose(base, layers).curve
    apart = []  # each layer's curve, its columns in the base, its mode and weight
    for layer in layers:
        m = as_joint_curve(layer.motion)
        names = [n for n in m.joints if layer.mask is None or n in layer.mask]
        keep = [m.joints.index(n) for n in names]
        apart.append((m.curve, keep, [base.joints.index(n) for n in names], layer.mode, layer.weight))
    times = np.random.default_rng(0).uniform(0.0, 10.0, cycles)

    def per_cycle(curve: object) -> float:
        def run() -> None:
            for t in times:
                curve.evaluate(t)  # type: ignore[attr-defined]

        return best_of(run, 3) / cycles

    def summed() -> None:  # what a loop would do without the composition: every curve, each cycle
        for t in times:
            total = base.curve.evaluate(t)
            for curve, keep, columns, mode, weight in apart:
                values = curve.evaluate(t)[:, :, keep]
                if mode == "add":
                    total[:, :, columns] += weight * values
                else:
                    total[:, :, columns] = (1.0 - weight) * total[:, :, columns] + weight * values

    live = live_layers(base, layers)

    summed_live = LayerSum(tuple(live), len(base.joints))

    def layered() -> None:  # a live robot's cycle: the base's state, and the layers' sum added to it
        for t in times:
            state = base.curve.state_at(t)
            summed_live.add_to(state, t)

    def base_state() -> None:
        for t in times:
            base.curve.state_at(t)

    cycle = per_cycle(composed)  # measured once, beside each of its two references
    return [
        ComposeRow(
            "compose 5 layers and prove",
            best_of(prove, repeat),
            "prove the base alone",
            best_of(prove_base, repeat),
            PROOF_TARGET_S,
        ),
        ComposeRow(
            "one cycle: the composed curve", cycle, "the base curve alone", per_cycle(base.curve), CYCLE_TARGET_S
        ),
        ComposeRow("one cycle: the composed curve", cycle, "6 curves apart, summed", best_of(summed, 3) / cycles, None),
        ComposeRow(
            "one cycle: 5 live layers on the base",
            best_of(layered, 3) / cycles,
            "the base's state alone",
            best_of(base_state, 3) / cycles,
            CYCLE_TARGET_S,
        ),
    ]


def live_layers(base: JointCurve, layers: list[Layer]) -> list[LiveLayer]:
    """The five layers as a live robot runs them (motionkit.layers), faded in long ago and
    steady: each one's curve on its joints, added each cycle with its weight (an override is
    added here at its weight: a live layer adds)."""
    out = []
    for k, layer in enumerate(layers):
        m = as_joint_curve(layer.motion)
        names = [n for n in m.joints if layer.mask is None or n in layer.mask]
        curve = m.curve
        keep = [m.joints.index(n) for n in names]
        picked = PiecewisePolynomial(curve.breakpoints_s, curve.coeffs[:, :, keep], curve.periodic)
        columns = np.array([base.joints.index(n) for n in names], dtype=np.intp)
        envelope = eased_weight(np.zeros(3), layer.weight, -2.0, 1.0)
        peaks = Peaks.none(len(base.joints))
        out.append(LiveLayer(k + 1, columns, picked, 0.0, envelope, math.inf, peaks, layer.weight))
    return out


def render_compose(rows: list[ComposeRow]) -> str:
    body = [
        [
            r.name,
            format_time(r.ours_s),
            r.reference_name,
            format_time(r.reference_s),
            f"{r.ours_s / r.reference_s:.2f}",
            "-" if r.target_s is None else f"<= {format_time(r.target_s)}: {verdict(r.met)}",
        ]
        for r in rows
    ]
    return table(
        ["workload", "ours", "reference", "time", "ratio", "target"],
        body,
        "llrlr",
        notes=[
            "(the tripod, 18 joints, a 1.2 s loop, under five looping layers; times are medians; a cycle "
            "evaluates position, velocity and acceleration at one time, as the loop does)"
        ],
    )


__all__ = ["ComposeRow", "compose_rows", "live_layers", "render_compose", "workload"]
