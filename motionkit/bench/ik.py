"""``motionkit bench ik``: inverse kinematics of reachable random points, each solved alone from a
random start, by :func:`motionkit.ik.inverse` and by ikpy (the reference, measured in the same
run on the same targets from the same starts) on the shipped arm and on the Bioloid GP
humanoid's left leg (a public URDF). A solve succeeds when forward kinematics puts the link within 0.1 mm
of the point with every joint within its bounds.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from motionkit.bench.report import format_time, percent, table, verdict
from motionkit.errors import InputError
from motionkit.files import shipped
from motionkit.ik import Target, inverse
from motionkit.kinematics import Description, link_frames, load_urdf

SUCCESS_TARGET = 0.995
ERROR_TARGET_M = 1e-4
RATIO_TARGET = 0.2


@dataclass(frozen=True)
class Chain:
    """A workload: the URDF, the joints solved for (root to tip), the link asked, and the
    elements ikpy's chain is built from (links and joints, alternating, from the root)."""

    name: str
    urdf: Path
    joints: tuple[str, ...]
    link: str
    ikpy_elements: tuple[str, ...]


@dataclass(frozen=True)
class Solver:
    """One solver's results on a workload: successes, the worst error among them, and the
    median and total solve time."""

    success: float
    worst_error_m: float
    median_s: float


@dataclass(frozen=True)
class IkRow:
    chain: str
    targets: int
    ours: Solver
    ikpy: Solver | None  # None where ikpy is not installed

    @property
    def ratio(self) -> float:
        return math.nan if self.ikpy is None else self.ours.median_s / self.ikpy.median_s

    @property
    def met(self) -> bool | None:
        if self.ours.success < SUCCESS_TARGET or self.ours.worst_error_m > ERROR_TARGET_M:
            return False
        return None if self.ikpy is None else self.ratio <= RATIO_TARGET


def chains() -> list[Chain]:
    """The shipped arm (six joints, the fingertip) and the Bioloid GP humanoid's left leg (five;
    its URDF is a public one, shipped with its motions)."""
    arm = Chain(
        "arm (6 joints)",
        shipped("arm/arm.urdf"),
        ("base_yaw", "shoulder", "elbow", "wrist_pitch", "wrist_roll", "gripper"),
        "fingertip",
        ("base_link",),
    )
    leg = ("l_hip", "l_thigh", "l_shin", "l_heel", "l_foot")
    gp = Chain(
        "Bioloid GP leg (5 joints)",
        shipped("bioloid-gp/BioloidGP.URDF"),
        leg,
        "l_foot",
        ("torso", *(name for joint in leg for name in (joint, joint))),  # each joint's child link is named as it is
    )
    return [arm, gp]


def problems(description: Description, chain: Chain, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``count`` reachable points (where random joints within the bounds put the link) and as
    many random starts within the bounds."""
    joints = [description.joint(name) for name in chain.joints]
    low = np.array([j.lower for j in joints], dtype=float)
    high = np.array([j.upper for j in joints], dtype=float)
    rng = np.random.default_rng(seed)
    q = rng.uniform(low, high, size=(count, len(joints)))
    frames = link_frames(description, {name: q[:, k] for k, name in enumerate(chain.joints)})[chain.link]
    return frames[:, :3, 3].copy(), rng.uniform(low, high, size=(count, len(joints)))


def _judged(description: Description, chain: Chain, q: np.ndarray, points: np.ndarray) -> tuple[float, float]:
    """Success share and the worst error among successes, by forward kinematics and the bounds."""
    joints = [description.joint(name) for name in chain.joints]
    low = np.array([j.lower for j in joints], dtype=float)
    high = np.array([j.upper for j in joints], dtype=float)
    frames = link_frames(description, {name: q[:, k] for k, name in enumerate(chain.joints)})[chain.link]
    error = np.linalg.norm(frames[:, :3, 3] - points, axis=1)
    inside = np.all((q >= low - 1e-9) & (q <= high + 1e-9), axis=1)
    ok = (error <= ERROR_TARGET_M) & inside
    return float(ok.mean()), float(error[ok].max()) if ok.any() else math.inf


def _ikpy(chain: Chain) -> tuple[Any, list[int]] | None:
    """ikpy's chain of the same URDF (the joints solved for marked active) and where those joints
    sit in it; None where ikpy is not installed."""
    try:
        from ikpy.chain import Chain as IkpyChain
    except ImportError:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ikpy warns of the fixed links in a chain it is given
        built = IkpyChain.from_urdf_file(str(chain.urdf), base_elements=list(chain.ikpy_elements))
        mask = [link.name in chain.joints for link in built.links]
        built = IkpyChain.from_urdf_file(
            str(chain.urdf), base_elements=list(chain.ikpy_elements), active_links_mask=mask
        )
    where = [k for k, link in enumerate(built.links) if link.name in chain.joints]
    if [built.links[k].name for k in where] != list(chain.joints):
        raise InputError(f"ikpy's chain of {chain.urdf.name} is not {', '.join(chain.joints)}")
    return built, where


def solve_both(
    description: Description, chain: Chain, points: np.ndarray, starts: np.ndarray
) -> tuple[Solver, Solver | None]:
    """Each point solved by ours, then by ikpy from the same start, in turn (so a machine that
    slows for a while slows both alike); each judged by forward kinematics and the bounds."""
    reference = _ikpy(chain)
    mine, theirs = np.zeros_like(starts), np.zeros_like(starts)
    my_times: list[float] = []
    their_times: list[float] = []
    for k in range(points.shape[0]):
        began = time.perf_counter()
        result = inverse(description, Target(chain.link, xyz_m=points[k]), starts[k], chain.joints, strict=False)
        my_times.append(time.perf_counter() - began)
        mine[k] = result.positions_rad[0]
        if reference is not None:
            built, where = reference
            initial = np.zeros(len(built.links))
            initial[where] = starts[k]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                began = time.perf_counter()
                solution = built.inverse_kinematics(points[k], initial_position=initial)
                their_times.append(time.perf_counter() - began)
            theirs[k] = np.asarray(solution)[where]
    ours = Solver(*_judged(description, chain, mine, points), float(np.median(my_times)))
    if reference is None:
        return ours, None
    return ours, Solver(*_judged(description, chain, theirs, points), float(np.median(their_times)))


def ik_rows(count: int, seed: int) -> list[IkRow]:
    rows = []
    for chain in chains():
        description = load_urdf(chain.urdf)
        points, starts = problems(description, chain, count, seed)
        rows.append(IkRow(chain.name, count, *solve_both(description, chain, points, starts)))
    return rows


def render_ik(rows: list[IkRow]) -> str:
    def cells(solver: Solver | None) -> list[str]:
        if solver is None:
            return ["-", "-", "-"]
        worst = "-" if math.isinf(solver.worst_error_m) else f"{solver.worst_error_m * 1e3:.4f} mm"
        return [percent(solver.success), worst, format_time(solver.median_s)]

    body = [
        [
            r.chain,
            str(r.targets),
            *cells(r.ours),
            *cells(r.ikpy),
            "-" if r.ikpy is None else f"{r.ratio:.3f}",
            verdict(r.met),
        ]
        for r in rows
    ]
    return table(
        ["chain", "points", "ours ok", "worst", "median", "ikpy ok", "worst", "median", "ratio", "targets"],
        body,
        "l",
        notes=[
            "(each point solved alone from a random start, the same for both; ok: within "
            f"{ERROR_TARGET_M * 1e3:g} mm and the bounds, by forward kinematics; targets: ok >= "
            f"{SUCCESS_TARGET:.1%}, worst <= {ERROR_TARGET_M * 1e3:g} mm, median <= {RATIO_TARGET:g} x ikpy's;",
            " ikpy not installed: pip install ikpy)",
        ],
    )


__all__ = ["IkRow", "chains", "ik_rows", "render_ik"]
