"""A robot's kinematics from its URDF: the description read (:mod:`.urdf`), where its links are
for given joints (forward kinematics, vectorised over samples), and joints that put links where
they are asked (:mod:`.ik`: inverse kinematics, vectorised over a batch of targets)."""

from motionkit.kinematics.ik import ANGLE_TOLERANCE_RAD, POSITION_TOLERANCE_M, IKResult, Target, inverse
from motionkit.kinematics.urdf import (
    JOINT_TYPES,
    MAX_URDF_NUMBER,
    Description,
    FloatArray,
    Shape,
    UrdfJoint,
    forward_kinematics,
    link_frames,
    link_points,
    load_urdf,
    mesh_path,
    parse_urdf,
    rpy_matrix,
    shape_points,
    stl_points,
)

__all__ = [
    "ANGLE_TOLERANCE_RAD",
    "JOINT_TYPES",
    "MAX_URDF_NUMBER",
    "POSITION_TOLERANCE_M",
    "Description",
    "FloatArray",
    "IKResult",
    "Shape",
    "Target",
    "UrdfJoint",
    "forward_kinematics",
    "inverse",
    "link_frames",
    "link_points",
    "load_urdf",
    "mesh_path",
    "parse_urdf",
    "rpy_matrix",
    "shape_points",
    "stl_points",
]
