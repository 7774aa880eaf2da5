"""``robot.toml``: the hardware — its bus or buses, and per joint its servo, bus, mounting and limits."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionkit.curve import FloatArray
from motionkit.errors import InputError
from motionkit.files import beside
from motionkit.limits import JointLimits
from motionkit.profiles.schema import Section, parse_toml, read_toml, suggest
from motionkit.servo_models import ServoModel, lookup

if TYPE_CHECKING:
    from motionkit.compose import MirrorMap

JOINT_KEYS = (
    "name",
    "id",
    "model",
    "min_deg",
    "max_deg",
    "max_velocity_deg_s",
    "max_acceleration_deg_s2",
    "max_jerk_deg_s3",
    "offset_deg",
    "direction",
    "bus",
    "mirror",
    "mirror_flips",
)
BUS_KEYS = ("name", "protocol", "baud", "port")
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_.-]*$")
MAX_ID = 252  # 253 is reserved and 254 is the broadcast id (ROBOTIS Protocol 2.0)


@dataclass(frozen=True)
class Joint:
    """One joint: its servo, how the servo is mounted, and its limits (radians inside)."""

    name: str
    id: int
    model: ServoModel
    min_rad: float
    max_rad: float
    max_velocity_rad_s: float
    max_acceleration_rad_s2: float
    max_jerk_rad_s3: float | None
    offset_rad: float  # the joint's zero, measured from the servo's centre
    direction: int  # +1: joint and servo turn the same way; -1: opposite
    offset_deg: float = 0.0  # offset_rad as the file gave it, for exact degree conversions
    bus: str = "bus"  # the name of the bus its servo is on
    mirror: str | None = None  # its counterpart on the other side (itself: a centre joint), as declared
    mirror_flips: bool | None = None  # whether its angle changes sign on the other side, as declared

    @cached_property
    def codec(self) -> JointCodec:
        """This joint's angles as its servo's ticks (a :class:`JointCodec` of scalars, so any
        shape of angles or ticks converts element by element)."""
        return JointCodec.of([self], scalar=True)

    def servo_rad(self, joint_rad: ArrayLike) -> FloatArray:
        """Servo angle from its centre for a joint angle."""
        return self.codec.servo_rad(joint_rad)

    def joint_rad(self, servo_rad: ArrayLike) -> FloatArray:
        """Joint angle for a servo angle from its centre (inverse of :meth:`servo_rad`)."""
        return self.codec.joint_rad(servo_rad)

    def to_ticks(self, joint_rad: ArrayLike) -> NDArray[np.int64]:
        """Goal ticks for joint angles, rounded to the nearest tick."""
        return self.codec.ticks(joint_rad)

    def from_ticks(self, ticks: ArrayLike) -> FloatArray:
        """Joint angles for ticks."""
        return self.codec.from_ticks(ticks)

    def ticks_from_degrees(self, joint_deg: ArrayLike) -> NDArray[np.int64]:
        """Ticks for joint angles in degrees (the inverse of :meth:`degrees_from_ticks`)."""
        return self.codec.ticks_from_degrees(joint_deg)

    def degrees_from_ticks(self, ticks: ArrayLike) -> FloatArray:
        """Joint angles in degrees for ticks, computed in degrees (exact for whole-tick offsets)."""
        return self.codec.degrees_from_ticks(ticks)


@dataclass(frozen=True)
class JointCodec:
    """Joint angles as servo ticks and back, for several joints at once (the last axis of every
    array is the joint): ``tick = zero_tick + (offset + direction * angle) / resolution``.

    The one place where a joint's mounting (offset, direction) and its servo's encoding (centre
    tick, resolution) meet: the buses, the emulator and the file formats all convert through it.
    Servo angles are radians from the servo's centre; joint angles radians (or degrees, for the
    ``*_degrees`` pair, computed in degrees so that whole-tick offsets convert exactly).
    """

    zero_tick: FloatArray
    rad_per_tick: FloatArray
    deg_per_tick: FloatArray
    direction: FloatArray
    offset_rad: FloatArray
    offset_deg: FloatArray

    @classmethod
    def of(cls, joints: Sequence[Joint], scalar: bool = False) -> JointCodec:
        """The codec of ``joints`` in this order; ``scalar`` for one joint, as 0-d arrays."""

        def column(values: list[float]) -> FloatArray:
            array = np.array(values, dtype=np.float64)
            return array.reshape(()) if scalar else array

        return cls(
            zero_tick=column([j.model.zero_tick for j in joints]),
            rad_per_tick=column([j.model.rad_per_tick for j in joints]),
            deg_per_tick=column([j.model.deg_per_tick for j in joints]),
            direction=column([j.direction for j in joints]),
            offset_rad=column([j.offset_rad for j in joints]),
            offset_deg=column([j.offset_deg for j in joints]),
        )

    def servo_rad(self, joint_rad: ArrayLike) -> FloatArray:
        """Servo angles from their centres for joint angles."""
        return self.offset_rad + self.direction * np.asarray(joint_rad, dtype=np.float64)

    def joint_rad(self, servo_rad: ArrayLike) -> FloatArray:
        """Joint angles for servo angles from their centres (inverse of :meth:`servo_rad`)."""
        return self.direction * (np.asarray(servo_rad, dtype=np.float64) - self.offset_rad)

    def servo_ticks(self, servo_rad: ArrayLike) -> FloatArray:
        """Ticks, not rounded, for servo angles from their centres."""
        return self.zero_tick + np.asarray(servo_rad, dtype=np.float64) / self.rad_per_tick

    def servo_rad_of_ticks(self, ticks: ArrayLike) -> FloatArray:
        """Servo angles from their centres for ticks (inverse of :meth:`servo_ticks`)."""
        return (np.asarray(ticks, dtype=np.float64) - self.zero_tick) * self.rad_per_tick

    def ticks(self, joint_rad: ArrayLike) -> NDArray[np.int64]:
        """Goal ticks for joint angles, rounded to the nearest tick."""
        return np.rint(self.servo_ticks(self.servo_rad(joint_rad))).astype(np.int64)

    def from_ticks(self, ticks: ArrayLike) -> FloatArray:
        """Joint angles for ticks."""
        return self.joint_rad(self.servo_rad_of_ticks(ticks))

    def ticks_from_degrees(self, joint_deg: ArrayLike) -> NDArray[np.int64]:
        """Ticks for joint angles in degrees (the inverse of :meth:`degrees_from_ticks`)."""
        servo = self.offset_deg + self.direction * np.asarray(joint_deg, dtype=np.float64)
        return np.rint(self.zero_tick + servo / self.deg_per_tick).astype(np.int64)

    def degrees_from_ticks(self, ticks: ArrayLike) -> FloatArray:
        """Joint angles in degrees for ticks, computed in degrees (exact for whole-tick offsets)."""
        servo = (np.asarray(ticks, dtype=np.float64) - self.zero_tick) * self.deg_per_tick
        return self.direction * (servo - self.offset_deg)


@dataclass(frozen=True)
class Bus:
    """One bus of a robot: its name, protocol and baud rate, and the port it is on where the
    file says (a port given where the robot is played comes first)."""

    name: str
    protocol: int
    baud: int
    port: str | None = None


@dataclass(frozen=True)
class Robot:
    """A robot from its ``robot.toml``: name, file, its buses, and its joints in order (each on
    one of the buses). :meth:`on_bus` gives the robot of one bus, which a bus driver or an
    emulated chain takes."""

    name: str
    path: Path
    buses: tuple[Bus, ...]
    joints: tuple[Joint, ...]
    urdf: Path | None = None  # the robot's description ([robot] urdf, relative to the file), for kinematics

    @property
    def bus(self) -> Bus:
        """The robot's one bus; InputError naming them where it has several."""
        if len(self.buses) != 1:
            raise InputError(
                f"{self.path}: robot {self.name!r} has {len(self.buses)} buses "
                f"({', '.join(b.name for b in self.buses)}): name the one meant"
            )
        return self.buses[0]

    @property
    def protocol(self) -> int:
        """The protocol of the robot's one bus (see :attr:`bus`)."""
        return self.bus.protocol

    @property
    def baud(self) -> int:
        """The baud rate of the robot's one bus (see :attr:`bus`)."""
        return self.bus.baud

    def on_bus(self, name: str) -> Robot:
        """The robot of one bus: that bus alone and its joints, in robot order."""
        for bus in self.buses:
            if bus.name == name:
                joints = tuple(j for j in self.joints if j.bus == name)
                return Robot(self.name, self.path, (bus,), joints, self.urdf)
        raise InputError(f"{self.path}: no bus {name!r}{suggest(name, [b.name for b in self.buses])}")

    def bus_indices(self, name: str) -> tuple[int, ...]:
        """Where the joints of bus ``name`` stand in robot order."""
        return tuple(k for k, j in enumerate(self.joints) if j.bus == name)

    @property
    def names(self) -> tuple[str, ...]:
        """The joints' names, in robot order."""
        return tuple(j.name for j in self.joints)

    @cached_property
    def codec(self) -> JointCodec:
        """Every joint's angles as its servo's ticks, in robot order."""
        return JointCodec.of(self.joints)

    @property
    def neutral_rad(self) -> FloatArray:
        """Where simulated and emulated servos stand at power-up, joint angles in robot order:
        each joint's zero, or the middle of its range when zero is outside it."""
        return np.array([0.0 if j.min_rad <= 0.0 <= j.max_rad else 0.5 * (j.min_rad + j.max_rad) for j in self.joints])

    def joint(self, name: str) -> Joint:
        """The joint called ``name``; InputError naming the nearest names otherwise."""
        for joint in self.joints:
            if joint.name == name:
                return joint
        raise InputError(f"{self.path}: no joint {name!r}{suggest(name, self.names)}")

    def mirroring(self) -> MirrorMap:
        """Each joint's counterpart and whether its angle flips, from the ``mirror`` and
        ``mirror_flips`` keys (a pair declared on either side); joints that declare none are
        left out (a motion that drives them cannot be mirrored)."""
        from motionkit.compose import MirrorMap

        partner: dict[str, str] = {}
        flips: dict[str, bool] = {}
        for j in self.joints:
            if j.mirror is not None:
                partner[j.name], partner[j.mirror] = j.mirror, j.name
        for j in self.joints:
            if j.name in partner:
                other = self.joint(partner[j.name])
                flips[j.name] = bool(j.mirror_flips if j.mirror_flips is not None else other.mirror_flips)
        return MirrorMap(partner, flips)

    def limits(self, names: tuple[str, ...] | None = None) -> JointLimits:
        """Limits of the named joints (all, in robot order, by default)."""
        joints = [self.joint(n) for n in names] if names is not None else list(self.joints)
        jerk = [j.max_jerk_rad_s3 for j in joints]
        return JointLimits(
            min_rad=np.array([j.min_rad for j in joints]),
            max_rad=np.array([j.max_rad for j in joints]),
            max_velocity_rad_s=np.array([j.max_velocity_rad_s for j in joints]),
            max_acceleration_rad_s2=np.array([j.max_acceleration_rad_s2 for j in joints]),
            max_jerk_rad_s3=None if any(v is None for v in jerk) else np.array(jerk, dtype=np.float64),
            names=tuple(j.name for j in joints),
        )


def _joint(section: Section, buses: dict[str, Bus]) -> Joint:
    name = section.string("name")
    if not _NAME.match(name):
        section.fail(f"joint name {name!r} must start with a letter and hold only letters, digits, _ . -")
    section.joint = name
    if len(buses) > 1 or section.has("bus"):
        bus_name = section.string("bus") if section.has("bus") else ""
        if not bus_name:
            section.fail(f'the robot has {len(buses)} buses ({", ".join(buses)}): say which with bus = "..."')
        if bus_name not in buses:
            section.fail(f"bus {bus_name!r} is not a [[bus]] of the file{suggest(bus_name, list(buses))}")
    else:
        bus_name = next(iter(buses))
    bus = buses[bus_name]
    where = "[bus] protocol is" if len(buses) == 1 else f"bus {bus.name!r} has protocol"
    protocol = bus.protocol
    servo_id = section.integer("id")
    if not 0 <= servo_id <= MAX_ID:
        section.fail(f"id {servo_id} is outside 0..{MAX_ID}")
    model_name = section.string("model")
    try:
        model = lookup(model_name)
    except InputError as err:
        section.fail(str(err.args[0]))
    if model.protocol == 1 and protocol != 1:
        section.fail(f"{model.name} speaks only Protocol 1.0, but {where} {protocol}")
    if model.protocol == 2 and protocol != 2:
        hint = f"; an MX servo in Protocol 1.0 firmware is model {model.name}-P1" if model.name.startswith("MX") else ""
        section.fail(f"{model.name} is driven in Protocol 2.0, but {where} {protocol}{hint}")
    low, high = section.number("min_deg"), section.number("max_deg")
    if not low < high:
        section.fail(f"min_deg ({low:g}) must be below max_deg ({high:g})")
    direction = section.integer("direction", 1)
    if direction not in (1, -1):
        section.fail(f"direction must be 1 or -1, got {direction}")
    offset_deg = section.number("offset_deg") if section.has("offset_deg") else 0.0
    jerk = section.optional_positive("max_jerk_deg_s3")
    joint = Joint(
        name=name,
        id=servo_id,
        model=model,
        min_rad=math.radians(low),
        max_rad=math.radians(high),
        max_velocity_rad_s=math.radians(section.positive("max_velocity_deg_s")),
        max_acceleration_rad_s2=math.radians(section.positive("max_acceleration_deg_s2")),
        max_jerk_rad_s3=None if jerk is None else math.radians(jerk),
        offset_rad=math.radians(offset_deg),
        direction=direction,
        offset_deg=offset_deg,
        bus=bus_name,
        mirror=section.string("mirror") if section.has("mirror") else None,
        mirror_flips=section.boolean("mirror_flips") if section.has("mirror_flips") else None,
    )
    for key, value in (("min_deg", joint.min_rad), ("max_deg", joint.max_rad)):
        servo = float(joint.servo_rad(value))
        if not model.min_rad - 1e-9 <= servo <= model.max_rad + 1e-9:
            span = f"{math.degrees(model.min_rad):.1f}..{math.degrees(model.max_rad):.1f} deg"
            section.fail(
                f"{key} {math.degrees(value):g} puts the servo at {math.degrees(servo):.1f} deg from its "
                f"centre, beyond the {model.name}'s range {span}"
            )
    return joint


def _bus(section: Section, name: str) -> Bus:
    protocol = section.integer("protocol")
    if protocol not in (1, 2):
        section.fail(f"protocol must be 1 or 2, got {protocol}")
    baud = section.integer("baud")
    if baud <= 0:
        section.fail(f"baud must be > 0, got {baud}")
    port = section.string("port") if section.has("port") else None
    return Bus(name, protocol, baud, port or None)


def _buses(top: Section, file: str) -> dict[str, Bus]:
    """``[bus]`` (one bus, named "bus"), or ``[[bus]]`` tables each with a name."""
    raw = top.raw("bus")
    if isinstance(raw, dict):
        return {"bus": _bus(Section(raw, file, "[bus]", BUS_KEYS), "bus")}
    tables = top.tables("bus")
    if not tables:
        top.fail("[[bus]] needs at least one table")
    buses: dict[str, Bus] = {}
    for index, table in enumerate(tables):
        section = Section(table, file, f"[[bus]] {index}", BUS_KEYS)
        name = section.string("name")
        if not _NAME.match(name):
            section.fail(f"bus name {name!r} must start with a letter and hold only letters, digits, _ . -")
        if name in buses:
            section.fail(f"bus name {name!r} is used twice")
        buses[name] = _bus(section, name)
    return buses


def load_robot(path: str | Path, text: str | None = None) -> Robot:
    """Read and validate a ``robot.toml``; raises ProfileError naming the file and joint. With
    ``text``, that text is read as though it were the file at ``path`` (which need not exist)."""
    path = Path(path)
    file = str(path)
    data = read_toml(path, "robot file") if text is None else parse_toml(text, file)
    top = Section(data, file, "the robot file", ("robot", "bus", "joint"))
    robot = Section(top.raw("robot"), file, "[robot]", ("name", "urdf"))
    # the description is read only where it is needed (previews, kinematics): a robot file
    # copied without its URDF still drives its servos
    urdf = beside(path, robot.string("urdf")) if robot.has("urdf") else None
    buses = _buses(top, file)
    tables = top.tables("joint")
    if not tables:
        top.fail("no [[joint]] tables: a robot needs at least one joint")
    joints: list[Joint] = []
    for index, table in enumerate(tables):
        known = table.get("name") if isinstance(table, dict) and isinstance(table.get("name"), str) else None
        joint = _joint(Section(table, file, f"[[joint]] {index}", JOINT_KEYS, joint=known), buses)
        for other in joints:
            if other.name == joint.name:
                top.fail(f"joint name {joint.name!r} is used twice", joint=joint.name)
            if other.id == joint.id and other.bus == joint.bus:
                where = "" if len(buses) == 1 else f" on bus {joint.bus!r}"
                top.fail(f"servo id {joint.id} is used by {other.name!r} and {joint.name!r}{where}", joint=joint.name)
        joints.append(joint)
    idle = [name for name in buses if not any(j.bus == name for j in joints)]
    if idle:
        top.fail(f"bus {idle[0]!r} has no joints")
    _check_mirrors(top, joints)
    return Robot(robot.string("name"), path, tuple(buses.values()), tuple(joints), urdf)


def _check_mirrors(top: Section, joints: list[Joint]) -> None:
    """Each pair declared once or twice alike: a counterpart that exists, taken by no other
    joint, with one sign rule."""
    names = [j.name for j in joints]
    by_name = {j.name: j for j in joints}
    for j in joints:
        if j.mirror_flips is not None and j.mirror is None:
            top.fail("mirror_flips needs mirror = the counterpart's name (its own for a centre joint)", joint=j.name)
        if j.mirror is None:
            continue
        if j.mirror not in by_name:
            top.fail(f"mirror {j.mirror!r} is not a joint of the file{suggest(j.mirror, names)}", joint=j.name)
        other = by_name[j.mirror]
        if other.mirror is not None and other.mirror != j.name:
            top.fail(
                f"mirror {j.mirror!r}, whose own mirror is {other.mirror!r}: a pair names each other", joint=j.name
            )
        claimed = [k.name for k in joints if k.mirror == j.mirror and k.name != j.name and k.name != j.mirror]
        if claimed:
            top.fail(f"mirror {j.mirror!r} is the counterpart of {claimed[0]!r} too", joint=j.name)
        if None not in (j.mirror_flips, other.mirror_flips) and j.mirror_flips != other.mirror_flips:
            top.fail(
                f"mirror_flips differs from its counterpart {other.name!r}'s: a pair has one sign rule", joint=j.name
            )


def robot_toml(robot: Robot) -> str:
    """The text of a robot.toml for ``robot``: what :func:`load_robot` reads back to the same
    buses and joints (the URDF as an absolute path; limits in degrees, as converted)."""
    from motionkit.profiles.writer import number, string

    several = len(robot.buses) > 1
    lines = ["[robot]", f"name = {string(robot.name)}"]
    if robot.urdf is not None:
        lines.append(f"urdf = {string(str(robot.urdf))}")
    for bus in robot.buses:
        lines += ["", "[[bus]]" if several else "[bus]"]
        if several:
            lines.append(f"name = {string(bus.name)}")
        lines += [f"protocol = {bus.protocol}", f"baud = {bus.baud}"]
        if bus.port is not None:
            lines.append(f"port = {string(bus.port)}")
    for j in robot.joints:
        lines += [
            "",
            "[[joint]]",
            f"name = {string(j.name)}",
            f"id = {j.id}",
            f"model = {string(j.model.name)}",
            f"min_deg = {number(math.degrees(j.min_rad))}",
            f"max_deg = {number(math.degrees(j.max_rad))}",
            f"max_velocity_deg_s = {number(math.degrees(j.max_velocity_rad_s))}",
            f"max_acceleration_deg_s2 = {number(math.degrees(j.max_acceleration_rad_s2))}",
        ]
        if j.max_jerk_rad_s3 is not None:
            lines.append(f"max_jerk_deg_s3 = {number(math.degrees(j.max_jerk_rad_s3))}")
        if j.offset_deg:
            lines.append(f"offset_deg = {number(j.offset_deg)}")
        if j.direction != 1:
            lines.append(f"direction = {j.direction}")
        if several:
            lines.append(f"bus = {string(j.bus)}")
        if j.mirror is not None:
            lines.append(f"mirror = {string(j.mirror)}")
        if j.mirror_flips is not None:
            lines.append(f"mirror_flips = {'true' if j.mirror_flips else 'false'}")
    return "\n".join(lines) + "\n"
