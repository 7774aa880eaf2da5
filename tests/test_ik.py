"""Inverse kinematics (motionkit.kinematics.inverse) on this project's arm and on robots it did not design: the
Poppy Humanoid's leg, the Bioloid GP's legs, the OpenManipulator-X (a mimic joint), the pan-tilt
head looking at things. Targets are made by forward kinematics from random joints, so each is
reachable; the solver starts from other random joints."""

from __future__ import annotations

import math

import numpy as np
import pytest

from motionkit.errors import InputError
from motionkit.kinematics import (
    ANGLE_TOLERANCE_RAD,
    POSITION_TOLERANCE_M,
    Description,
    Target,
    inverse,
    link_frames,
    load_urdf,
)
from tests.paths import ROOT

ARM = ROOT / "profiles" / "arm" / "arm.urdf"
PAN_TILT = ROOT / "profiles" / "pan-tilt" / "pan-tilt.urdf"
POPPY = ROOT / "tests" / "data" / "public" / "poppy-humanoid" / "Poppy_Humanoid.URDF"
GP = ROOT / "profiles" / "bioloid-gp" / "BioloidGP.URDF"
OMX = ROOT / "tests" / "data" / "public" / "open-manipulator-x" / "open_manipulator_x.urdf"
POPPY_LEG = ("r_hip_x", "r_hip_z", "r_hip_y", "r_knee_y", "r_ankle_y")


def bounds_of(description: Description, joints: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    chosen = [description.joint(name) for name in joints]
    return np.array([j.lower for j in chosen]), np.array([j.upper for j in chosen])


def random_frames(
    description: Description, joints: tuple[str, ...], link: str, count: int, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random joints within the bounds, and where they put ``link`` (origins, rotations)."""
    low, high = bounds_of(description, joints)
    q = np.random.default_rng(seed).uniform(low, high, size=(count, len(joints)))
    frames = link_frames(description, {name: q[:, j] for j, name in enumerate(joints)})[link]
    return q, frames[:, :3, 3], frames[:, :3, :3]


def placed(description: Description, result: object, link: str) -> np.ndarray:
    q = result.positions_rad  # type: ignore[attr-defined]
    names = result.joints  # type: ignore[attr-defined]
    return link_frames(description, {n: q[:, j] for j, n in enumerate(names)})[link]


@pytest.mark.parametrize(
    ("urdf", "joints", "link"),
    [
        (ARM, None, "fingertip"),
        (POPPY, POPPY_LEG, "r_foot"),
        (GP, ("l_hip", "l_thigh", "l_shin", "l_heel", "l_foot"), "l_foot"),
        (OMX, ("joint1", "joint2", "joint3", "joint4"), "end_effector_link"),
    ],
)
def test_reachable_points_are_reached_from_random_seeds_within_the_bounds(
    urdf: object, joints: tuple[str, ...] | None, link: str
) -> None:
    description = load_urdf(urdf)  # type: ignore[arg-type]
    names = joints or tuple(j.name for j in description.movable)
    _, xyz, _ = random_frames(description, names, link, 400, seed=1)
    low, high = bounds_of(description, names)
    seeds = np.random.default_rng(2).uniform(low, high, size=(400, len(names)))
    result = inverse(description, Target(link, xyz_m=xyz), seed_rad=seeds, joints=names, strict=False)
    assert result.converged.mean() >= 0.995
    assert result.position_error_m[result.converged].max() <= POSITION_TOLERANCE_M
    assert np.all(result.positions_rad >= low) and np.all(result.positions_rad <= high)  # never past a bound
    reached = placed(description, result, link)[:, :3, 3]  # judged by forward kinematics, not the solver
    assert np.linalg.norm(reached - xyz, axis=1)[result.converged].max() <= 1e-4  # 0.1 mm


def test_a_whole_pose_of_the_hand_and_a_foot_with_the_other_planted() -> None:
    arm = load_urdf(ARM)
    names = ("base_yaw", "shoulder", "elbow", "wrist_pitch", "wrist_roll")
    _, xyz, rot = random_frames(arm, names, "hand", 100, seed=3)
    result = inverse(arm, Target("hand", xyz_m=xyz, rotation=rot), joints=names, strict=False)
    assert result.converged.mean() >= 0.99
    frames = placed(arm, result, "hand")[result.converged]
    angles = np.arccos(np.clip((np.einsum("bij,bij->b", frames[:, :3, :3], rot[result.converged]) - 1) / 2, -1, 1))
    assert angles.max() <= ANGLE_TOLERANCE_RAD * 1.01
    # Poppy lifts its right foot 3 cm, level, while the left stays where it stands
    poppy = load_urdf(POPPY)
    legs = (*POPPY_LEG, "l_hip_x", "l_hip_z", "l_hip_y", "l_knee_y", "l_ankle_y")
    stand = link_frames(poppy, {"r_knee_y": -0.3, "r_hip_y": 0.15, "l_knee_y": 0.3, "l_hip_y": -0.15})
    right, left = stand["r_foot"][0], stand["l_foot"][0]
    lifted = inverse(
        poppy,
        [
            Target("r_foot", xyz_m=right[:3, 3] + [0.0, 0.0, 0.03], rotation=right[:3, :3]),
            Target("l_foot", xyz_m=left[:3, 3], rotation=left[:3, :3]),
        ],
        joints=legs,
        seed_rad={"r_knee_y": -0.3, "r_hip_y": 0.15, "l_knee_y": 0.3, "l_hip_y": -0.15},
    )
    after = link_frames(poppy, lifted.pose())
    assert np.allclose(after["l_foot"][0, :3, 3], left[:3, 3], atol=1e-5)
    assert np.allclose(after["r_foot"][0, :3, 3] - right[:3, 3], [0.0, 0.0, 0.03], atol=1e-5)


def test_the_head_looks_at_a_point_and_along_a_direction() -> None:
    head = load_urdf(PAN_TILT)
    point = np.array([0.6, 0.3, 0.4])
    result = inverse(head, Target("camera", axis=[1.0, 0.0, 0.0], look_at_m=point))
    frame = link_frames(head, result.pose())["camera"][0]
    toward = (point - frame[:3, 3]) / np.linalg.norm(point - frame[:3, 3])
    assert math.degrees(math.acos(min(1.0, float(frame[:3, 0] @ toward)))) < 0.01
    along = inverse(head, Target("camera", axis=[1.0, 0.0, 0.0], direction=[0.0, -1.0, -0.3]))
    frame = link_frames(head, along.pose())["camera"][0]
    assert np.allclose(frame[:3, 0], np.array([0.0, -1.0, -0.3]) / math.hypot(1.0, 0.3), atol=1e-4)


def test_the_analytic_jacobian_is_the_derivative_of_the_frames() -> None:
    from motionkit.kinematics.ik import _asked, _Chain, _evaluate

    omx_joints = ("joint1", "joint2", "joint3", "joint4")
    for urdf, names, link in (
        (ARM, None, "fingertip"),
        (OMX, omx_joints, "link5"),
        (OMX, (*omx_joints, "gripper_left_joint"), "gripper_right_link"),  # prismatic, and a mimic of it
    ):
        description = load_urdf(urdf)
        joints = names or tuple(j.name for j in description.movable)
        chain = _Chain(description, joints, None)
        asks = [
            _asked(Target(link, xyz_m=[0.1, 0.1, 0.1], rotation=np.eye(3)), description.links, "t"),
            _asked(Target(link, axis=[0, 0, 1], look_at_m=[1.0, 0.5, 2.0]), description.links, "t"),
        ]
        q = np.random.default_rng(4).uniform(-1.0, 1.0, size=(1, len(joints)))
        rows = np.arange(1)
        _, jacobian, _, _ = _evaluate(chain, asks, q, {}, rows)
        for j in range(len(joints)):
            step = np.zeros_like(q)
            step[0, j] = 1e-6
            ahead, behind = (_evaluate(chain, asks, q + s, {}, rows)[0] for s in (step, -step))
            assert np.allclose((ahead - behind) / 2e-6, jacobian[:, :, j], atol=1e-6)


def test_a_mimic_joint_moves_with_its_master() -> None:
    omx = load_urdf(OMX)
    names = ("joint1", "joint2", "joint3", "joint4", "gripper_left_joint")
    low, high = bounds_of(omx, names)
    q = (low + high) / 2
    target = link_frames(omx, dict(zip(names, q, strict=True)))["gripper_right_link"][0, :3, 3]
    result = inverse(omx, Target("gripper_right_link", xyz_m=target), joints=names)
    reached = link_frames(omx, result.pose())["gripper_right_link"][0, :3, 3]
    assert np.linalg.norm(reached - target) <= POSITION_TOLERANCE_M


def test_an_unreachable_target_says_how_far_out_of_reach_in_millimetres() -> None:
    arm = load_urdf(ARM)
    with pytest.raises(
        InputError,
        match=r"link 'fingertip': \(0\.0, 0\.0, 1000\.0\) mm is out of reach: the closest "
        r"it gets within the joints' limits is (39\d|40[01])\.\d mm away",
    ):
        inverse(arm, Target("fingertip", xyz_m=[0.0, 0.0, 1.0]))
    result = inverse(arm, Target("fingertip", xyz_m=[[0.0, 0.0, 1.0], [0.1, 0.1, 0.2]]), strict=False)
    assert result.converged.tolist() == [False, True]
    assert 0.390 < result.position_error_m[0, 0] <= 0.4005  # straight up, the fingertip is 600 mm high


@pytest.mark.parametrize(
    ("target", "message"),
    [
        (Target("gripperr", xyz_m=[0, 0, 0.3]), "the URDF has no link 'gripperr'"),
        (Target("hand"), "asks nothing"),
        (Target("hand", xyz_m=[0, 0, math.nan]), "xyz_m must be finite"),
        (Target("hand", xyz_m=[0, 0]), r"xyz_m must have shape \(3,\)"),
        (Target("hand", rotation=np.ones((3, 3))), "rotation must be a rotation matrix"),
        (Target("hand", axis=[0, 0, 1]), "an axis points along a direction or at a point"),
        (Target("hand", axis=[0, 0, 0], direction=[1, 0, 0]), "axis must not be zero"),
        (Target("hand", direction=[1, 0, 0]), "give axis too"),
    ],
)
def test_bad_targets_are_refused_saying_what_is_wrong(target: Target, message: str) -> None:
    with pytest.raises(InputError, match=message):
        inverse(load_urdf(ARM), target)


def test_a_link_the_urdf_does_not_have_is_refused_with_the_links_it_has() -> None:
    """look_at's link is "head" unless told; the shipped pan-tilt's is "camera"."""
    with pytest.raises(InputError, match=r"no link 'head' \(its links: base_link, pan_link, tilt_link, camera\)"):
        inverse(load_urdf(PAN_TILT), Target("head", axis=[1, 0, 0], look_at_m=[1, 0, 0]))


def test_a_link_none_of_the_joints_moves_is_refused_naming_them() -> None:
    with pytest.raises(InputError, match=r"none of the joints solved for \(elbow\) moves base_link, turret"):
        inverse(
            load_urdf(ARM), [Target("base_link", xyz_m=[0, 0, 1]), Target("turret", xyz_m=[0, 0, 1])], joints=["elbow"]
        )


def test_bounds_given_in_a_call_hold_in_that_call_only() -> None:
    """The solver keeps its view of a URDF between calls (a tracker solves at 100 Hz): a call
    with narrower bounds gets them, and the next call without them gets the URDF's again."""
    arm = load_urdf(ARM)
    names = ("base_yaw", "shoulder", "elbow", "wrist_pitch")
    target = Target("fingertip", xyz_m=[0.0, 0.2, 0.2])
    free = inverse(arm, target, joints=names)
    assert free.positions_rad[0, 0] > 1.0  # the point is to the side: the base turns toward it
    held = {"base_yaw": (-0.5, 0.5)}
    narrowed = inverse(arm, target, joints=names, bounds=held, strict=False)
    assert not narrowed.converged[0] and -0.5 <= narrowed.positions_rad[0, 0] <= 0.5
    again = inverse(arm, target, joints=names)
    assert again.converged[0] and np.allclose(again.positions_rad, free.positions_rad)


def test_a_batch_is_solved_as_its_members_would_be_alone() -> None:
    arm = load_urdf(ARM)
    names = tuple(j.name for j in arm.movable)
    _, xyz, _ = random_frames(arm, names, "fingertip", 5, seed=7)
    seeds = np.zeros((5, len(names)))
    batch = inverse(arm, Target("fingertip", xyz_m=xyz), seed_rad=seeds)
    for k in range(5):
        alone = inverse(arm, Target("fingertip", xyz_m=xyz[k]), seed_rad=seeds[k])
        assert np.allclose(alone.positions_rad[0], batch.positions_rad[k], atol=1e-9)


def test_a_batch_member_that_restarts_gets_the_restarts_it_gets_alone() -> None:
    """Random starts on the Bioloid GP's leg end in local minima often (at the joints' bounds):
    a member's restarts are drawn for it alone, so a batch does not change its answer (a shared
    generator gave one of 1,000 members other draws, and it was given up 0.08 mm short)."""
    gp = load_urdf(GP)
    leg = ("l_hip", "l_thigh", "l_shin", "l_heel", "l_foot")
    _, xyz, _ = random_frames(gp, leg, "l_foot", 24, seed=11)
    low, high = bounds_of(gp, leg)
    seeds = np.random.default_rng(12).uniform(low, high, size=(24, len(leg)))
    batch = inverse(gp, Target("l_foot", xyz_m=xyz), seed_rad=seeds, joints=leg)
    alone = [inverse(gp, Target("l_foot", xyz_m=xyz[k]), seed_rad=seeds[k], joints=leg) for k in range(24)]
    assert sum(result.starts > 1 for result in alone) >= 5  # restarts happened
    for k, result in enumerate(alone):
        assert np.allclose(result.positions_rad[0], batch.positions_rad[k], atol=1e-9)


def test_bench_ik_prints_each_chain_beside_ikpy() -> None:
    from tests.clirun import invoke

    result = invoke(["bench", "ik", "--points", "20"])
    lines = result.stdout.splitlines()
    assert lines[0].split()[:3] == ["chain", "points", "solver"]
    rows = [line.split() for line in lines if line.startswith(("arm", "Bioloid GP leg"))]
    ours = [cells for cells in rows if "motionkit" in cells]
    ikpy = [cells for cells in rows if "ikpy" in cells]
    assert len(ours) == 2 and len(ikpy) == 2  # ikpy is in the test extras: always measured here
    for cells in ours:
        assert "100.0%" in cells or "95.0%" in cells  # every point, or all but one, of 20
        assert cells[-1] in ("met", "MISSED") and float(cells[-2]) > 0  # a ratio beside ikpy, measured
    for cells in ikpy:
        assert cells[-1] == "1.000"  # the reference, against itself
    verdicts = [cells[-1] for cells in ours]
    assert result.exit_code == (1 if "MISSED" in verdicts else 0), result.output


def test_placo_in_bench_ik_solves_the_same_robot_where_it_is_installed() -> None:
    """PlaCo (the compare extra; not in the test extras, it holds numpy below 2.4) reads each
    chain's URDF with its joints renamed and its meshes left out: where it says it reached a point,
    motionkit's forward kinematics finds the link there."""
    pytest.importorskip("placo")
    from motionkit.bench.ik import _judged, _placo, chains, problems

    for chain in chains():
        description = load_urdf(chain.urdf)
        points, starts = problems(description, chain, 20, seed=3)
        solve = _placo(chain)
        assert solve is not None
        reached = np.array([solve(points[k], starts[k]) for k in range(20)])
        success, worst = _judged(description, chain, reached, points)
        assert success >= 0.3 and worst <= 1e-4


def test_joints_that_do_not_move_the_link_stay_where_they_start() -> None:
    """Solving a hand on a whole humanoid (every joint free) moves that arm only: the legs and
    the other arm keep their seed, through the restarts too (a place out of reach makes many)."""
    gp = load_urdf(GP)
    names = tuple(j.name for j in gp.movable)
    seed = {name: 0.1 for name in names}
    arm = ("l_shoulder", "l_arm", "l_hand")
    for place in ([0.05, 0.2, 0.1], [0.0, 0.0, 5.0]):
        result = inverse(gp, Target("l_hand", xyz_m=place), seed_rad=seed, joints=names, strict=False)
        pose = result.pose()
        assert all(pose[n] == 0.1 for n in names if n not in arm)
    assert result.starts > 1 and not result.converged[0]
