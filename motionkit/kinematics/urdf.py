"""Robot descriptions (URDF) and forward kinematics over them, vectorised over time samples.

A URDF is read with the standard library (``xml.etree``): its links, and its joints with their
type (revolute, continuous, prismatic, fixed), parent and child links, origin (``xyz`` and
``rpy``: roll about x, then pitch about y, then yaw about z, all about the parent's fixed axes),
axis (made a unit vector: the format asks for one, and readers differ on others), limits and
``mimic``. Anything else the format holds (inertia, visuals, collisions, meshes) is not needed
to place the frames, and is not read.

:func:`forward_kinematics` places every link frame: a link's frame is its parent's, moved by
the joint's origin, then by the joint's motion about (or along) its axis. It takes one angle
per joint, or arrays of samples (a whole sampled motion in one call), and gives each link's
origin in the root link's frame.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from collections import Counter, deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionkit.errors import InputError
from motionkit.files import read_text

FloatArray = NDArray[np.float64]
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")


@dataclass(frozen=True)
class UrdfJoint:
    """One joint of a URDF: its kind, the links it joins, where its frame sits on the parent's
    (``origin``, 4 x 4), its unit ``axis``, its limits where given (radians or metres, and per
    second) and the joint it mimics (``multiplier * that + offset``)."""

    name: str
    kind: str
    parent: str
    child: str
    origin: FloatArray
    axis: FloatArray
    lower: float | None
    upper: float | None
    velocity: float | None
    mimic: tuple[str, float, float] | None


@dataclass(frozen=True)
class Shape:
    """One ``<visual>`` or ``<collision>`` geometry of a link: where it sits in the link's frame
    (``origin``, 4 x 4), its kind (box, cylinder, sphere, mesh) and sizes (metres: a box's three
    sides, a cylinder's radius and length, a sphere's radius, a mesh's scale), and a mesh's file
    as the URDF names it."""

    role: str
    kind: str
    origin: FloatArray
    sizes: tuple[float, ...]
    filename: str = ""


@dataclass(frozen=True)
class Description:
    """A parsed URDF: its name, its root link, and its joints in an order where each joint's
    parent link is placed before it."""

    name: str
    root: str
    links: tuple[str, ...]
    joints: tuple[UrdfJoint, ...]
    source: str
    file_order: tuple[str, ...] = ()  # the joints' names as the file lists them
    shapes: Mapping[str, tuple[Shape, ...]] = field(default_factory=dict)  # link -> its geometry

    def joint(self, name: str) -> UrdfJoint:
        """The joint called ``name``; InputError if there is none."""
        for joint in self.joints:
            if joint.name == name:
                return joint
        raise InputError(f"{self.source}: no joint {name!r}")

    def lineage(self, link: str) -> tuple[UrdfJoint, ...]:
        """The joints from the root link down to ``link``, in that order (fixed ones too)."""
        parent = {j.child: j for j in self.joints}
        found: list[UrdfJoint] = []
        while link in parent:
            found.append(parent[link])
            link = parent[link].parent
        return tuple(reversed(found))

    @property
    def movable(self) -> tuple[UrdfJoint, ...]:
        """The joints that move on their own (not fixed, not mimicking another)."""
        return tuple(j for j in self.joints if j.kind != "fixed" and j.mimic is None)


# The largest size a URDF's number may have: metres of an origin, radians of an angle or a limit
# (a robot a thousand kilometres across is not one; past this the kinematics would overflow).
MAX_URDF_NUMBER = 1e6


def _numbers(
    text: str | None, count: int, default: tuple[float, ...], where: str, bound: float = MAX_URDF_NUMBER
) -> tuple[float, ...]:
    if text is None:
        return default
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        raise InputError(f"{where}: {text[:40]!r} is not {count} numbers") from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise InputError(f"{where}: {text[:40]!r} is not {count} finite numbers")
    if any(abs(v) > bound for v in values):
        raise InputError(f"{where}: {text[:40]!r} holds a number beyond ±{bound:g}")
    return values


def rpy_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """The rotation of a URDF ``rpy``: ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _optional(element: ElementTree.Element | None, key: str, where: str) -> float | None:
    if element is None or element.get(key) is None:
        return None
    return _numbers(element.get(key), 1, (), f"{where}: {key}")[0]


def _joint(element: ElementTree.Element, source: str) -> UrdfJoint:
    name = element.get("name")
    where = f"{source}: joint {name!r}" if name else f"{source}: a joint"
    if not name:
        raise InputError(f"{where} has no name")
    kind = element.get("type", "")
    if kind not in JOINT_TYPES:
        raise InputError(f"{where}: type {kind!r} is not one of {', '.join(JOINT_TYPES)}")
    links = []
    for tag in ("parent", "child"):
        node = element.find(tag)
        if node is None or not node.get("link"):
            raise InputError(f"{where} has no <{tag} link=...>")
        links.append(str(node.get("link")))
    origin_node = element.find("origin")
    xyz = _numbers(origin_node.get("xyz") if origin_node is not None else None, 3, (0.0, 0.0, 0.0), f"{where}: xyz")
    rpy = _numbers(origin_node.get("rpy") if origin_node is not None else None, 3, (0.0, 0.0, 0.0), f"{where}: rpy")
    origin = np.eye(4)
    origin[:3, :3] = rpy_matrix(*rpy)
    origin[:3, 3] = xyz
    axis_node = element.find("axis")
    text = axis_node.get("xyz") if axis_node is not None else None
    axis = np.array(_numbers(text, 3, (1.0, 0.0, 0.0), f"{where}: axis", bound=math.inf))  # a direction: any size
    if kind != "fixed":
        largest = float(np.abs(axis).max())
        if largest == 0 or largest < 1e-300:  # zero, or too small to have a direction in floats
            raise InputError(f"{where}: its axis is zero")
        axis = axis / largest  # first to at most 1, so the norm cannot overflow
        axis = axis / float(np.linalg.norm(axis))
    limit = element.find("limit")
    mimic_node = element.find("mimic")
    mimic = None
    if mimic_node is not None:
        if not mimic_node.get("joint"):
            raise InputError(f"{where}: <mimic> names no joint")
        factor = _optional(mimic_node, "multiplier", where)
        offset = _optional(mimic_node, "offset", where)
        mimic = (str(mimic_node.get("joint")), 1.0 if factor is None else factor, 0.0 if offset is None else offset)
    return UrdfJoint(
        name,
        kind,
        links[0],
        links[1],
        origin,
        axis,
        _optional(limit, "lower", where),
        _optional(limit, "upper", where),
        _optional(limit, "velocity", where),
        mimic,
    )


def parse_urdf(text: str, source: str = "the URDF") -> Description:
    """A URDF's text as a :class:`Description`; InputError (naming ``source``) if it is not one."""
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as err:
        raise InputError(f"{source}: not valid XML: {err}") from None
    if root.tag != "robot":
        raise InputError(f"{source}: the root element is <{root.tag}>, not <robot>")
    links = tuple(str(link.get("name")) for link in root.findall("link"))
    if not links or not all(links):
        raise InputError(f"{source}: a URDF needs <link name=...> elements")
    shapes = {str(link.get("name")): _shapes(link, source) for link in root.findall("link")}
    joints = [_joint(element, source) for element in root.findall("joint")]
    names = [j.name for j in joints]
    known_names = set(names)  # sets and queues throughout: linear in the number of joints
    if len(known_names) != len(names):
        twice = next(name for name, count in Counter(names).items() if count > 1)
        raise InputError(f"{source}: joint {twice!r} is defined twice")
    known = set(links)
    parents: dict[str, str] = {}
    for j in joints:
        for link in (j.parent, j.child):
            if link not in known:
                raise InputError(f"{source}: joint {j.name!r} names link {link!r}, which the URDF does not define")
        if j.child in parents:
            raise InputError(f"{source}: link {j.child!r} is the child of two joints")
        parents[j.child] = j.name
        if j.mimic is not None and j.mimic[0] not in known_names:
            raise InputError(f"{source}: joint {j.name!r} mimics {j.mimic[0]!r}, which the URDF does not define")
    roots = [link for link in links if link not in parents]
    if len(roots) != 1:
        raise InputError(f"{source}: the links form {'no tree' if not roots else 'more than one tree'} ({roots[:3]})")
    children: dict[str, list[UrdfJoint]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j)
    ordered: list[UrdfJoint] = []
    frontier = deque([roots[0]])
    while frontier:  # breadth first from the root: each joint after its parent link is placed
        link = frontier.popleft()
        for j in children.get(link, []):
            ordered.append(j)
            frontier.append(j.child)
    if len(ordered) != len(joints):  # every link has one parent, so the rest are loops
        placed = {j.name for j in ordered}
        stray = next(j for j in joints if j.name not in placed)
        raise InputError(f"{source}: the joints form a loop (through {stray.name!r})")
    return Description(root.get("name", ""), roots[0], links, tuple(ordered), source, tuple(names), shapes)


_SIZES = {"box": ("size", 3), "cylinder": (("radius", "length"), 2), "sphere": ("radius", 1)}


def _shapes(link: ElementTree.Element, source: str) -> tuple[Shape, ...]:
    """A link's visual and collision geometry; what cannot be read is left out (the kinematics
    never need it, only the preview's drawing does)."""
    found = []
    for role in ("visual", "collision"):
        for element in link.findall(role):
            geometry = element.find("geometry")
            shape = next(iter(geometry), None) if geometry is not None else None
            if shape is None:
                continue
            where = f"{source}: link {link.get('name')!r}: {role}"
            try:
                node = element.find("origin")
                xyz = _numbers(node.get("xyz") if node is not None else None, 3, (0.0, 0.0, 0.0), where)
                rpy = _numbers(node.get("rpy") if node is not None else None, 3, (0.0, 0.0, 0.0), where)
                if shape.tag == "mesh":
                    sizes = _numbers(shape.get("scale"), 3, (1.0, 1.0, 1.0), where)
                elif shape.tag == "box":
                    sizes = _numbers(shape.get("size"), 3, (), where)
                elif shape.tag == "cylinder":
                    sizes = (
                        _numbers(shape.get("radius"), 1, (), where)[0],
                        _numbers(shape.get("length"), 1, (), where)[0],
                    )
                elif shape.tag == "sphere":
                    sizes = _numbers(shape.get("radius"), 1, (), where)
                else:
                    continue
            except (InputError, IndexError):
                continue
            origin = np.eye(4)
            origin[:3, :3] = rpy_matrix(*rpy)
            origin[:3, 3] = xyz
            found.append(Shape(role, shape.tag, origin, tuple(sizes), shape.get("filename", "")))
    return tuple(found)


def mesh_path(urdf: Path, filename: str) -> Path | None:
    """The file a mesh's ``filename`` names, looked for as a robot's files are laid out:
    ``package://PKG/PATH`` under the URDF's folder or its parent (as ``PKG/PATH`` or ``PATH``),
    ``file://`` and plain paths as they are or beside the URDF; a name that differs only in
    case is taken too (a URDF written on Windows). None where no such file is found."""
    name = filename.removeprefix("file://")
    candidates: list[Path] = []
    if name.startswith("package://"):
        rest = name.removeprefix("package://")
        _, _, inner = rest.partition("/")
        for base in (urdf.parent, urdf.parent.parent):
            candidates += [base / rest, base / inner] if inner else [base / rest]
    else:
        candidates += [Path(name), urdf.parent / name]
    for path in candidates:
        if path.is_file():
            return path
        folder = path.parent
        if folder.is_dir():
            match = next((p for p in folder.iterdir() if p.name.lower() == path.name.lower() and p.is_file()), None)
            if match is not None:
                return match
    return None


def stl_points(path: Path, limit: int = 200_000) -> FloatArray:
    """The vertices of an STL file (binary or ASCII), (n, 3), at most ``limit`` triangles;
    InputError for a file that is neither."""
    data = path.read_bytes()
    if len(data) >= 84:
        count = int.from_bytes(data[80:84], "little")
        if 84 + 50 * count == len(data) and count <= limit:
            records = np.frombuffer(data, dtype=np.uint8, offset=84).reshape(count, 50)
            return np.ascontiguousarray(records[:, 12:48]).view("<f4").reshape(-1, 3).astype(np.float64)
    text = data[: 64 * 1024 * 1024].decode("ascii", "replace")
    values = [line.split()[1:4] for line in text.splitlines() if line.strip().startswith("vertex")]
    try:
        points = np.array(values[: 3 * limit], dtype=np.float64)
    except ValueError:
        raise InputError(f"{path}: not an STL file") from None
    if points.size == 0 or points.ndim != 2 or not np.all(np.isfinite(points)):
        raise InputError(f"{path}: not an STL file")
    return points


def shape_points(shape: Shape, urdf: Path) -> FloatArray | None:
    """Points on a shape's outside, in its link's frame (n, 3): a box's corners, a cylinder's
    rims, a sphere's six poles, a mesh's vertices; None for a mesh whose file is not found or
    cannot be read."""
    if shape.kind == "box":
        half = np.array(shape.sizes) / 2
        local = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    elif shape.kind == "cylinder":
        radius, length = shape.sizes
        angles = np.linspace(0, 2 * math.pi, 12, endpoint=False)
        rim = np.stack([radius * np.cos(angles), radius * np.sin(angles)], axis=1)
        local = np.concatenate([np.column_stack([rim, np.full(12, h)]) for h in (-length / 2, length / 2)])
    elif shape.kind == "sphere":
        local = np.concatenate([np.eye(3), -np.eye(3)]) * shape.sizes[0]
    else:
        path = mesh_path(urdf, shape.filename)
        if path is None:
            return None
        try:
            local = stl_points(path) * np.array(shape.sizes)
        except (InputError, OSError):
            return None
    points: FloatArray = local @ shape.origin[:3, :3].T + shape.origin[:3, 3]
    return points


def link_points(description: Description, urdf: Path, link: str) -> tuple[FloatArray | None, str]:
    """A link's geometry as points in its frame, from its visual geometry, else its collision
    geometry: the points and where they came from, or None and why there are none."""
    shapes = description.shapes.get(link, ())
    if not shapes:
        return None, "no geometry"
    for role in ("visual", "collision"):
        clouds = [shape_points(s, urdf) for s in shapes if s.role == role]
        found = [c for c in clouds if c is not None]
        if found:
            return np.concatenate(found), role
    return None, "its meshes are not found"


def load_urdf(path: Path) -> Description:
    """A URDF file, parsed (see :func:`parse_urdf`)."""
    return parse_urdf(read_text(Path(path), "URDF"), str(path))


def _motion(joint: UrdfJoint, q: FloatArray) -> FloatArray:
    """The joint's own motion for values ``q`` (samples,): 4 x 4 transforms (samples, 4, 4)."""
    moved = np.broadcast_to(np.eye(4), (q.size, 4, 4)).copy()
    if joint.kind == "prismatic":
        moved[:, :3, 3] = q[:, None] * joint.axis[None, :]
    elif joint.kind in ("revolute", "continuous"):
        x, y, z = joint.axis
        k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
        s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
        moved[:, :3, :3] = np.eye(3)[None] + s * k[None] + (1.0 - c) * (k @ k)[None]  # Rodrigues
    return moved


def forward_kinematics(urdf: str | Path | Description, positions_rad: Mapping[str, ArrayLike]) -> dict[str, FloatArray]:
    """Every link frame's origin in the root link's frame.

    ``urdf`` is a path or a parsed :class:`Description`; ``positions_rad`` maps joint names to
    angles (radians; metres for prismatic joints), each a float or an array of samples. Joints
    not given stand at 0; a mimic joint follows its joint. The result maps each link name to an
    ``(3,)`` array, or ``(samples, 3)`` when samples were given.
    """
    frames = link_frames(urdf, positions_rad)
    single = not any(np.ndim(v) == 1 for v in positions_rad.values())
    return {link: (frame[0, :3, 3].copy() if single else frame[:, :3, 3].copy()) for link, frame in frames.items()}


def link_frames(urdf: str | Path | Description, positions_rad: Mapping[str, ArrayLike]) -> dict[str, FloatArray]:
    """Every link frame in the root link's frame, as ``(samples, 4, 4)`` homogeneous transforms
    (one sample for angles given as floats); arguments as :func:`forward_kinematics`."""
    description = urdf if isinstance(urdf, Description) else load_urdf(Path(urdf))
    values: dict[str, FloatArray] = {}
    for name, value in positions_rad.items():
        description.joint(name)  # a joint the URDF lacks is an input error
        array = np.asarray(value, dtype=np.float64)
        if array.ndim > 1 or not np.all(np.isfinite(array)):
            raise InputError(f"positions_rad[{name!r}] must be finite, a number or a 1-D array of samples")
        values[name] = array
    sizes = {v.size for v in values.values() if v.ndim == 1}
    if len(sizes) > 1:
        raise InputError(f"positions_rad holds arrays of different lengths: {sorted(sizes)}")
    samples = sizes.pop() if sizes else 1
    frames = {description.root: np.broadcast_to(np.eye(4), (samples, 4, 4))}
    for joint in description.joints:
        if joint.mimic is not None:
            master, factor, offset = joint.mimic
            q = factor * np.broadcast_to(values.get(master, np.zeros(samples)), (samples,)) + offset
        else:
            q = np.broadcast_to(values.get(joint.name, np.zeros(samples)), (samples,)).astype(np.float64)
        frames[joint.child] = frames[joint.parent] @ joint.origin @ _motion(joint, q)
    return frames
