"""``motionkit bench ik``: inverse kinematics of reachable random points, each solved alone from a
random start, by :func:`motionkit.kinematics.inverse`, by ikpy (the reference of the time target) and by
PlaCo (where they are installed; measured in the same run on the same targets from the same
starts) on the shipped arm and on the Bioloid GP humanoid's left leg (a public URDF). A solve
succeeds when forward kinematics puts the link within 0.1 mm of the point with every joint
within its bounds.
"""

from __future__ import annotations

import math
import re
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionkit.bench.report import format_time, percent, table, verdict
from motionkit.errors import InputError
from motionkit.files import read_text, shipped
from motionkit.kinematics import POSITION_TOLERANCE_M, Description, Target, inverse, link_frames, load_urdf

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
    median solve time."""

    success: float
    worst_error_m: float
    median_s: float


@dataclass(frozen=True)
class IkRow:
    """A workload's results: motionkit's, and each reference's where it is installed (None where
    it is not)."""

    chain: str
    targets: int
    ours: Solver
    others: Mapping[str, Solver | None]

    @property
    def ratio(self) -> float:
        """Our median time over ikpy's (the target's reference)."""
        ikpy = self.others.get("ikpy")
        return math.nan if ikpy is None else self.ours.median_s / ikpy.median_s

    @property
    def met(self) -> bool | None:
        if self.ours.success < SUCCESS_TARGET or self.ours.worst_error_m > ERROR_TARGET_M:
            return False
        return None if math.isnan(self.ratio) else self.ratio <= RATIO_TARGET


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


def _bounds(description: Description, chain: Chain) -> tuple[np.ndarray, np.ndarray]:
    """The chain's joints' lower and upper bounds, from the URDF."""
    joints = [description.joint(name) for name in chain.joints]
    return np.array([j.lower for j in joints], dtype=float), np.array([j.upper for j in joints], dtype=float)


def _reached(description: Description, chain: Chain, q: np.ndarray) -> np.ndarray:
    """Where the joints ``q`` (points, joints) put the chain's link, by forward kinematics."""
    frames = link_frames(description, {name: q[:, k] for k, name in enumerate(chain.joints)})[chain.link]
    return frames[:, :3, 3].copy()


def problems(description: Description, chain: Chain, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``count`` reachable points (where random joints within the bounds put the link) and as
    many random starts within the bounds."""
    low, high = _bounds(description, chain)
    rng = np.random.default_rng(seed)
    points = _reached(description, chain, rng.uniform(low, high, size=(count, low.size)))
    return points, rng.uniform(low, high, size=(count, low.size))


def _judged(description: Description, chain: Chain, q: np.ndarray, points: np.ndarray) -> tuple[float, float]:
    """Success share and the worst error among successes, by forward kinematics and the bounds."""
    low, high = _bounds(description, chain)
    error = np.linalg.norm(_reached(description, chain, q) - points, axis=1)
    inside = np.all((q >= low - 1e-9) & (q <= high + 1e-9), axis=1)
    ok = (error <= ERROR_TARGET_M) & inside
    return float(ok.mean()), float(error[ok].max()) if ok.any() else math.inf


Solve = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (point, start) -> the joints reached


def _ikpy(chain: Chain) -> Solve | None:
    """ikpy's solve on the same URDF (the joints solved for marked active); None where ikpy is
    not installed."""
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

    def solve(point: np.ndarray, start: np.ndarray) -> np.ndarray:
        initial = np.zeros(len(built.links))
        initial[where] = start
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return np.asarray(built.inverse_kinematics(point, initial_position=initial))[where]

    return solve


def _placo(chain: Chain) -> Solve | None:
    """PlaCo's kinematics solver (quadratic programs on pinocchio, in C++) on the same URDF: a
    position task on the link, the other joints masked, its joint limits on, stepped until the
    link is within motionkit's own tolerance or 200 steps have gone by; None where PlaCo is not
    installed. PlaCo names a link's frame and its joint's alike: its joints are renamed for it,
    and its meshes left out (it would look for them)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # its pinocchio warns of a module it renamed
            import placo
    except ImportError:
        return None
    text = re.sub(r'<joint\s+name="([^"]+)"', r'<joint name="\1__joint"', read_text(chain.urdf, "URDF"))
    text = re.sub(r"<(visual|collision)\b.*?</\1>", "", text, flags=re.S)
    robot = placo.RobotWrapper("", placo.Flags.ignore_collisions, text)
    solver = placo.KinematicsSolver(robot)
    solver.mask_fbase(True)
    solver.enable_joint_limits(True)
    names = [f"{name}__joint" for name in chain.joints]
    for name in robot.joint_names():
        if name not in names:
            solver.mask_dof(name)
    task = solver.add_position_task(chain.link, np.zeros(3))

    def solve(point: np.ndarray, start: np.ndarray) -> np.ndarray:
        for name, value in zip(names, start, strict=True):
            robot.set_joint(name, float(value))
        robot.update_kinematics()
        task.target_world = point
        for _ in range(200):
            solver.solve(True)
            robot.update_kinematics()
            if np.linalg.norm(robot.get_T_world_frame(chain.link)[:3, 3] - point) <= POSITION_TOLERANCE_M:
                break
        return np.array([robot.get_joint(name) for name in names])

    return solve


REFERENCES: dict[str, Callable[[Chain], Solve | None]] = {"ikpy": _ikpy, "PlaCo": _placo}


def solve_all(
    description: Description, chain: Chain, points: np.ndarray, starts: np.ndarray
) -> tuple[Solver, dict[str, Solver | None]]:
    """Each point solved by ours, then by each reference from the same start, in turn (so a
    machine that slows for a while slows all alike); each judged by forward kinematics and the
    bounds."""
    references = {name: make(chain) for name, make in REFERENCES.items()}
    present = {name: solve for name, solve in references.items() if solve is not None}
    reached = {name: np.zeros_like(starts) for name in ("motionkit", *present)}
    times: dict[str, list[float]] = {name: [] for name in reached}
    for k in range(points.shape[0]):
        began = time.perf_counter()
        result = inverse(description, Target(chain.link, xyz_m=points[k]), starts[k], chain.joints, strict=False)
        times["motionkit"].append(time.perf_counter() - began)
        reached["motionkit"][k] = result.positions_rad[0]
        for name, solve in present.items():
            began = time.perf_counter()
            reached[name][k] = solve(points[k], starts[k])
            times[name].append(time.perf_counter() - began)
    judged = {
        name: Solver(*_judged(description, chain, reached[name], points), float(np.median(times[name])))
        for name in reached
    }
    return judged.pop("motionkit"), {name: judged.get(name) for name in references}


def ik_rows(count: int, seed: int) -> list[IkRow]:
    rows = []
    for chain in chains():
        description = load_urdf(chain.urdf)
        points, starts = problems(description, chain, count, seed)
        rows.append(IkRow(chain.name, count, *solve_all(description, chain, points, starts)))
    return rows


def render_ik(rows: list[IkRow]) -> str:
    """A line a chain and solver: successes, the worst error, the median time and its ratio to
    ikpy's; the targets' verdict on motionkit's line."""
    body = []
    missing = sorted({name for r in rows for name, solver in r.others.items() if solver is None})
    for r in rows:
        reference = r.others.get("ikpy")
        for name, solver in [("motionkit", r.ours), *r.others.items()]:
            if solver is None:
                continue
            worst = "-" if math.isinf(solver.worst_error_m) else f"{solver.worst_error_m * 1e3:.4f} mm"
            ratio = "-" if reference is None else f"{solver.median_s / reference.median_s:.3f}"
            mark = verdict(r.met) if name == "motionkit" else ""
            body.append(
                [
                    r.chain,
                    str(r.targets),
                    name,
                    percent(solver.success),
                    worst,
                    format_time(solver.median_s),
                    ratio,
                    mark,
                ]
            )
    notes = [
        "(each point solved alone from a random start, the same for all; ok: within "
        f"{ERROR_TARGET_M * 1e3:g} mm and the bounds, by forward kinematics; x ikpy: the median time over ikpy's;",
        f" targets: ok >= {SUCCESS_TARGET:.1%}, worst <= {ERROR_TARGET_M * 1e3:g} mm, median <= {RATIO_TARGET:g}"
        " x ikpy's; motionkit restarts from other starts where one fails, ikpy and PlaCo solve from the one start)",
    ]
    if missing:
        extras = {"ikpy": "test", "PlaCo": "compare"}
        brings = "; ".join(f'pip install -e ".[{extras[name]}]" brings {name}' for name in missing)
        notes.append(f"(not installed: {', '.join(missing)}: {brings})")
    return table(["chain", "points", "solver", "ok", "worst", "median", "x ikpy", "targets"], body, "lll", notes=notes)


__all__ = ["IkRow", "chains", "ik_rows", "render_ik"]
