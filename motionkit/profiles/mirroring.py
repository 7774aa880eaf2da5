"""A keyframe motion mirrored left for right, as a motion file of its own.

Each joint's column goes to its counterpart (robot.toml's ``mirror``), negated where the pair's
``mirror_flips`` says; so do the per-joint options (velocities, accelerations, Bézier handles,
end velocities). Every family fits each joint on its own and is odd in the poses (negated
keyframes give the negated curve), so the mirrored file's curve is exactly the mirrored curve
(:func:`motionkit.compose.mirror`); tests/test_compose.py holds that for every family.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from motionkit.compose import MirrorMap, as_joint_curve, mirror
from motionkit.files import resolve
from motionkit.profiles.motion import CARTESIAN_KEYS, Motion
from motionkit.profiles.writer import render_document

# the keys that hold one value per joint (a number for every joint, an array or a table)
_PER_JOINT = ("pose_deg", "velocity_deg_s", "acceleration_deg_s2", "handle_out_deg", "handle_in_deg")


def _mirrored(value: Any, joints: tuple[str, ...], mirroring: MirrorMap) -> Any:
    """One per-joint value in the file's own form, mirrored."""
    partner, flips = mirroring.partner, mirroring.flips
    if isinstance(value, dict):
        return {partner[name]: (-v if flips[name] else v) for name, v in value.items()}
    if isinstance(value, list):
        return [-value[joints.index(partner[n])] if flips[n] else value[joints.index(partner[n])] for n in joints]
    if all(flips[n] for n in joints) or not any(flips[n] for n in joints):
        return -value if flips[joints[0]] else value
    return [-value if flips[n] else value for n in joints]  # a number for every joint, but signs differ


def mirrored_motion(loaded: Motion, target: Path, mirroring: MirrorMap) -> str:
    """The text of ``loaded`` mirrored, as the motion file ``target`` (its robot path from there)."""
    mirror(as_joint_curve(loaded), mirroring)  # refuses a joint without a counterpart, naming it
    joints = loaded.joints
    document = json.loads(json.dumps(loaded.document))  # a deep copy of plain TOML data
    head = document["motion"]
    cartesian = 0
    for k, table in enumerate(document["keyframe"]):
        if "link" in table:  # a place on one side: mirrored as the joints it was resolved into
            for key in CARTESIAN_KEYS:
                table.pop(key, None)
            table["pose_deg"] = [float(v) for v in np.degrees(loaded.poses_rad[k])]
            cartesian += 1
        for key in _PER_JOINT:
            if key in table:
                table[key] = _mirrored(table[key], joints, mirroring)
    if "end_velocities_deg_s" in head:
        head["end_velocities_deg_s"] = [_mirrored(v, joints, mirroring) for v in head["end_velocities_deg_s"]]
    head["name"] = f"{head['name']}-mirrored"
    head["robot"] = os.path.relpath(resolve(loaded.robot.path), target.parent)
    comments = [f"Mirrored by `motionkit mirror` from {loaded.path.name}: each joint's keys are its counterpart's."]
    if cartesian:
        comments.append(
            f"Its {cartesian} Cartesian keyframe(s) are written as the joint angles they were resolved into."
        )
    return render_document(document, comments, {})
