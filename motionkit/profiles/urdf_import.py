"""``motionkit import urdf``: a ``robot.toml`` from a robot's URDF, and a motor map or a list of ids.

The URDF gives the joints' names, position limits (``lower``/``upper``, radians) and velocity
limits (``velocity``, where given). Which servo drives which joint comes from a motor map (the
format of the Bioloid GP's ``BioloidGPMotorMap.xml``: ``<motor id=".." name="<URDF joint>"
swap="1" offset="<radians>"/>``, ``swap`` a servo turning the other way, ``offset`` the
joint's angle with the servo at its centre: the joint is ``±servo + offset``, as the map's own
reader in the GP's simulator takes it) or from ids given in the URDF's joint order. The robot.toml keeps
``urdf = "..."``, relative to itself, so kinematics and previews find the description.

A joint's position limits are kept where its servo can reach them: a limit beyond the servo's
range (its offset taken into account) is brought in to the range, and the file says so.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ElementTree
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from motionkit.errors import InputError
from motionkit.files import read_text, resolve
from motionkit.kinematics import Description
from motionkit.profiles.writer import comment, number, string
from motionkit.servo_models import ServoModel


@dataclass(frozen=True)
class Motor:
    """One servo of a motor map: the URDF joint it drives, its id, its direction and offset."""

    joint: str
    id: int
    direction: int
    offset_rad: float


def read_motor_map(path: Path, id_offset: int = 0) -> list[Motor]:
    """The motors of a motor map file, in its order, each id moved by ``id_offset``."""
    source = str(path)
    try:
        root = ElementTree.fromstring(read_text(path, "motor map"))
    except ElementTree.ParseError as err:
        raise InputError(f"{source}: not valid XML: {err}") from None
    motors = []
    for index, element in enumerate(root.iter("motor")):
        where = f"{source}: motor {index}"
        name = element.get("name")
        if not name:
            raise InputError(f"{where} has no name (the URDF joint it drives)")
        try:
            servo_id = int(element.get("id", "")) + id_offset
            swap = int(element.get("swap", "0"))
            offset = float(element.get("offset", "0"))
        except ValueError:
            raise InputError(f"{where} ({name}): id, swap and offset must be numbers") from None
        if swap not in (0, 1) or not math.isfinite(offset) or abs(offset) > 2 * math.pi:
            raise InputError(f"{where} ({name}): swap is 0 or 1 and offset a number of radians within ±2π")
        direction = -1 if swap else 1
        # the map's joint angle is direction * servo + offset (the joint's angle with the servo
        # at its centre); robot.toml's servo is offset_deg + direction * joint
        motors.append(Motor(name, servo_id, direction, -direction * offset))
    if not motors:
        raise InputError(f"{source}: no <motor> elements")
    return motors


def motors_from_ids(description: Description, ids: Sequence[int]) -> list[Motor]:
    """One motor a movable URDF joint, in the URDF's joint order, with the ``ids`` given."""
    movable = description.movable
    if len(ids) != len(movable):
        names = ", ".join(j.name for j in movable)
        raise InputError(f"--ids gives {len(ids)} ids for the URDF's {len(movable)} movable joints ({names})")
    return [Motor(j.name, i, 1, 0.0) for j, i in zip(movable, ids, strict=True)]


def robot_text(
    description: Description,
    urdf: Path,
    out: Path,
    motors: Sequence[Motor],
    model: ServoModel,
    protocol: int,
    baud: int,
    max_velocity_deg_s: float,
    max_acceleration_deg_s2: float,
    sources: Sequence[str],
) -> str:
    """The robot.toml text for ``motors`` of ``description``; InputError for a joint the map names
    but the URDF lacks, one that cannot be a servo's (prismatic, fixed) or one without limits."""
    lines = [
        comment(f"Imported by `motionkit import urdf` from {', '.join(sources)}."),
        comment(
            f"Servos: {model.name}. Velocity limits: the URDF's, at most {max_velocity_deg_s:g} deg/s; "
            f"acceleration limits: {max_acceleration_deg_s2:g} deg/s^2 (a URDF has none)."
        ),
    ]
    lines += ["[robot]", f"name = {string(description.name or out.parent.name)}"]
    lines += [f"urdf = {string(os.path.relpath(resolve(urdf), resolve(out).parent))}", ""]
    lines += ["[bus]", f"protocol = {protocol}", f"baud = {baud}"]
    for motor in motors:
        joint = next((j for j in description.joints if j.name == motor.joint), None)
        if joint is None:
            raise InputError(f"{description.source}: the motor map names joint {motor.joint!r}, which the URDF lacks")
        if joint.kind not in ("revolute", "continuous"):
            raise InputError(f"{description.source}: joint {joint.name!r} is {joint.kind}, not a servo's")
        if joint.lower is None or joint.upper is None:
            raise InputError(
                f"{description.source}: joint {joint.name!r} has no <limit lower upper>: a servo needs them"
            )
        low, high = math.degrees(joint.lower), math.degrees(joint.upper)
        # the servo sits at offset + direction * q; keep q where the servo can go
        reach = sorted(
            (
                math.degrees(model.min_rad - motor.offset_rad) * motor.direction,
                math.degrees(model.max_rad - motor.offset_rad) * motor.direction,
            )
        )
        kept_low, kept_high = max(low, reach[0]), min(high, reach[1])
        if not kept_low < kept_high:
            raise InputError(f"{description.source}: joint {joint.name!r}'s limits are beyond its servo's range")
        velocity = (
            max_velocity_deg_s if joint.velocity is None else min(math.degrees(joint.velocity), max_velocity_deg_s)
        )
        lines += ["", "[[joint]]"]
        if (kept_low, kept_high) != (low, high):
            lines.append(comment(f"The URDF's limits {low:g}..{high:g} deg, brought in to the servo's reach."))
        lines += [
            f"name = {string(joint.name)}",
            f"id = {motor.id}",
            f"model = {string(model.name)}",
            f"min_deg = {number(kept_low)}",
            f"max_deg = {number(kept_high)}",
            f"max_velocity_deg_s = {number(velocity)}",
            f"max_acceleration_deg_s2 = {number(max_acceleration_deg_s2)}",
        ]
        if motor.offset_rad:
            lines.append(f"offset_deg = {number(math.degrees(motor.offset_rad))}")
        if motor.direction == -1:
            lines.append("direction = -1")
    return "\n".join(lines) + "\n"
