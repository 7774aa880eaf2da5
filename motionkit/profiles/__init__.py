"""Robot and motion files: load, validate, write, import."""

from __future__ import annotations

from pathlib import Path

from motionkit.files import output_target, resolve, write_text
from motionkit.profiles.layered import LayeredMotion, load_layered
from motionkit.profiles.motion import Motion, load_keyframe_motion
from motionkit.profiles.robot import Joint, Robot, load_robot
from motionkit.profiles.schema import Section, parse_toml, read_toml
from motionkit.profiles.sequence import SequenceMotion, load_sequence

AnyMotion = Motion | SequenceMotion | LayeredMotion
TOP_KEYS = ("motion", "keyframe", "sequence", "timing", "layer")


def load_any(
    path: Path, stack: tuple[Path, ...] = (), text: str | None = None, memo: dict[Path, AnyMotion] | None = None
) -> AnyMotion:
    """A motion file of either kind; ``stack`` holds the sequences that led here. With ``text``,
    that text is read as though it were the file at ``path`` (which need not exist). ``memo``
    holds the files loaded so far by this load: a part named again (however many sequences name
    it) is loaded once."""
    path = Path(path)
    memo = {} if memo is None else memo
    key = resolve(path) if text is None else None
    if key is not None and key in memo:
        return memo[key]
    data = read_toml(path, "motion file") if text is None else parse_toml(text, str(path))
    top = Section(data, str(path), "the motion file", TOP_KEYS)
    kinds = [k for k in ("keyframe", "sequence", "layer") if top.has(k)]
    if len(kinds) > 1:
        top.fail(
            f"a motion has [[keyframe]], [[sequence]] or [[layer]] tables, one kind: this has {' and '.join(kinds)}"
        )
    loaded: AnyMotion
    if top.has("sequence"):
        loaded = load_sequence(path, top, stack, memo)
    elif top.has("layer"):
        loaded = load_layered(path, top, stack, memo)
    else:
        loaded = load_keyframe_motion(path, top)
    if key is not None:
        memo[key] = loaded
    return loaded


def load_motion(path: str | Path) -> AnyMotion:
    """Read and validate a motion file (keyframes or a sequence) and its robot file.

    Raises ProfileError with one line naming the file, and the keyframe and joint where they apply.
    """
    return load_any(Path(path))


def write_robot(path: Path, text: str) -> Robot:
    """Write a robot file only once its text loads, as the file it becomes."""
    target = output_target(path)
    loaded = load_robot(target, text=text)
    write_text(target, text)
    return loaded


def write_motion(path: Path, text: str) -> AnyMotion:
    """Write a motion file only once its text loads, as the file it becomes (its robot found
    from there): nothing unproven is written. The motion as loaded; ProfileError if it does not
    load, InputError if ``path`` cannot be written (see :mod:`motionkit.files`)."""
    target = output_target(path)
    loaded = load_any(target, text=text)
    write_text(target, text)
    return loaded


__all__ = [
    "TOP_KEYS",
    "AnyMotion",
    "Joint",
    "LayeredMotion",
    "Motion",
    "Robot",
    "Section",
    "SequenceMotion",
    "load_any",
    "load_motion",
    "load_robot",
    "read_toml",
    "write_motion",
    "write_robot",
]
