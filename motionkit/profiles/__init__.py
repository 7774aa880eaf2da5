"""Robot and motion files: load, validate, write, import."""

from __future__ import annotations

from pathlib import Path

from motionkit.profiles.motion import Motion, load_keyframe_motion
from motionkit.profiles.robot import Joint, Robot, load_robot
from motionkit.profiles.schema import Section, read_toml
from motionkit.profiles.sequence import SequenceMotion, load_sequence

AnyMotion = Motion | SequenceMotion
TOP_KEYS = ("motion", "keyframe", "sequence")


def load_any(path: Path, stack: tuple[Path, ...] = ()) -> AnyMotion:
    """A motion file of either kind; ``stack`` holds the sequences that led here."""
    path = Path(path)
    top = Section(read_toml(path, "motion file"), str(path), "the motion file", TOP_KEYS)
    if top.has("keyframe") and top.has("sequence"):
        top.fail("a motion has [[keyframe]] tables or [[sequence]] tables, not both")
    if top.has("sequence"):
        return load_sequence(path, top, stack)
    return load_keyframe_motion(path, top)


def load_motion(path: str | Path) -> AnyMotion:
    """Read and validate a motion file (keyframes or a sequence) and its robot file.

    Raises ProfileError with one line naming the file, and the keyframe and joint where they apply.
    """
    return load_any(Path(path))


__all__ = [
    "AnyMotion",
    "Joint",
    "Motion",
    "Robot",
    "Section",
    "SequenceMotion",
    "load_any",
    "load_motion",
    "load_robot",
    "read_toml",
]
