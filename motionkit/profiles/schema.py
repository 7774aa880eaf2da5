"""Reading TOML tables strictly: every key known, every value of its type, every number finite.

Each failure is one :class:`~motionkit.errors.ProfileError` line that names the file, and the
keyframe and joint where they apply.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any, NoReturn

from motionkit.errors import InputError, ProfileError
from motionkit.files import read_text

_MISSING: Any = object()

# The numbers files may hold (docs/formats.md, "Ranges", lists the same): key -> (lowest, highest),
# inclusive. Every other number is finite and at most MAX_MAGNITUDE in size. The floors on limits
# keep the exact check's ratios finite; the ceilings are far beyond any servo.
MAX_MAGNITUDE = 1e9
RANGES: dict[str, tuple[float, float]] = {
    "t_s": (-1e6, 1e6),
    "path_s": (-1e6, 1e6),
    "period_s": (1e-3, 1e6),
    "transition_s": (1e-3, 1e4),
    "loops": (1, 10_000),
    "min_deg": (-1e5, 1e5),
    "max_deg": (-1e5, 1e5),
    "offset_deg": (-1e5, 1e5),
    "pose_deg": (-1e5, 1e5),
    "handle_in_deg": (-1e5, 1e5),
    "handle_out_deg": (-1e5, 1e5),
    "velocity_deg_s": (-1e6, 1e6),
    "end_velocities_deg_s": (-1e6, 1e6),
    "acceleration_deg_s2": (-1e8, 1e8),
    "max_velocity_deg_s": (1e-3, 1e6),
    "max_acceleration_deg_s2": (1e-3, 1e8),
    "max_jerk_deg_s3": (1e-3, 1e10),
    "tension": (-1.0, 1.0),
    "continuity": (-1.0, 1.0),
    "bias": (-1.0, 1.0),
}


MAX_DEPTH = 16  # arrays and tables nested deeper than this are refused


def _depth(value: object) -> int:
    """How deeply arrays and tables nest in ``value`` (iteratively: a deep value cannot overflow the stack)."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        item, depth = stack.pop()
        children = item.values() if isinstance(item, dict) else item if isinstance(item, list) else ()
        for child in children:
            if isinstance(child, dict | list):
                if depth + 1 > MAX_DEPTH:
                    return depth + 1
                stack.append((child, depth + 1))
        deepest = max(deepest, depth)
    return deepest


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """Parse a TOML file (a regular file of at most :data:`~motionkit.files.MAX_FILE_BYTES`,
    nested at most :data:`MAX_DEPTH` deep), turning every way it can fail into one clear line."""
    try:
        text = read_text(path, what)
    except InputError as err:
        raise ProfileError(str(path), str(err).removeprefix(f"{path}: ")) from None
    return parse_toml(text, str(path))


def parse_toml(text: str, file: str) -> dict[str, Any]:
    """TOML text (of the file called ``file`` in messages), nested at most :data:`MAX_DEPTH` deep."""
    data: dict[str, Any] | None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ProfileError(file, f"not valid TOML: {err}") from None
    except RecursionError:  # deeper than the parser's stack: deeper than MAX_DEPTH too
        data = None
    if data is None or _depth(data) > MAX_DEPTH:
        raise ProfileError(file, f"arrays or tables nested more than {MAX_DEPTH} deep")
    return data


def suggest(key: str, known: Iterable[str]) -> str:
    """' (did you mean ...?)' for the nearest of ``known`` to ``key``, or ''."""
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _type_name(value: object) -> str:
    return {bool: "a boolean", str: "a string", list: "an array", dict: "a table"}.get(
        type(value), f"a {type(value).__name__}"
    )


def _short(value: object) -> str:
    """``value`` for a message, at most 40 characters."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}...({len(text)} characters)"


class Section:
    """One TOML table, checked against the keys it may hold."""

    def __init__(
        self,
        data: object,
        file: str,
        where: str,
        known: Iterable[str],
        keyframe: int | None = None,
        joint: str | None = None,
    ) -> None:
        self.file, self.where, self.keyframe, self.joint = file, where, keyframe, joint
        if not isinstance(data, dict):
            self.fail(f"{where} must be a table, not {_type_name(data)}")
        self.data: dict[str, Any] = data
        self.known = tuple(known)
        for key in data:
            if key not in self.known:
                self.fail(f"unknown key {key!r} in {where}{suggest(key, self.known)}")

    def fail(self, message: str, joint: str | None = None) -> NoReturn:
        """Raise ProfileError with ``message``, naming the file, the table and the keyframe or joint."""
        raise ProfileError(self.file, message, self.keyframe, joint if joint is not None else self.joint)

    def has(self, key: str) -> bool:
        """Whether the table has ``key``."""
        return key in self.data

    def raw(self, key: str, default: Any = _MISSING) -> Any:
        """The value of ``key`` as TOML gave it (``default`` when absent; without one, a missing key fails)."""
        if key in self.data:
            return self.data[key]
        if default is _MISSING:
            self.fail(f"missing key {key!r} in {self.where}")
        return default

    def number(self, key: str) -> float:
        """``key`` as a finite number."""
        return self.as_number(self.raw(key), key)

    def optional_number(self, key: str) -> float | None:
        """``key`` as a finite number, or None when absent."""
        return self.as_number(self.data[key], key) if key in self.data else None

    def as_number(self, value: object, label: str, joint: str | None = None) -> float:
        """``value`` (called ``label`` in messages) as a finite float within ``label``'s range
        (:data:`RANGES`, else at most :data:`MAX_MAGNITUDE` in size); fails on booleans,
        strings, NaN and infinity."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(f"{label} must be a number, not {_type_name(value)}", joint)
        if isinstance(value, float) and not math.isfinite(value):
            self.fail(f"{label} is {value}; numbers must be finite", joint)
        low, high = RANGES.get(label, (-MAX_MAGNITUDE, MAX_MAGNITUDE))
        if not low <= value <= high:  # compared before any conversion: an int of 400 digits stays exact
            shown = f"{value:.6g}" if isinstance(value, float) else _short(value)
            self.fail(f"{label} is {shown}; allowed {low:g}..{high:g}", joint)
        return float(value)

    def positive(self, key: str) -> float:
        """``key`` as a number > 0."""
        value = self.number(key)
        if value <= 0:
            self.fail(f"{key} must be > 0, got {value:g}")
        return value

    def optional_positive(self, key: str) -> float | None:
        """``key`` as a number > 0, or None when absent."""
        return self.positive(key) if key in self.data else None

    def integer(self, key: str, default: int | None = None) -> int:
        """``key`` as a whole number (``default`` when absent) within ``key``'s range."""
        value = self._given(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(f"{key} must be a whole number, not {_type_name(value)} ({_short(value)})")
        low, high = RANGES.get(key, (-MAX_MAGNITUDE, MAX_MAGNITUDE))
        if not low <= value <= high:
            self.fail(f"{key} is {_short(value)}; allowed {low:,.0f}..{high:,.0f}")
        return value

    def string(self, key: str, default: str | None = None) -> str:
        """``key`` as a non-empty string (``default`` when absent)."""
        value = self._given(key, default)
        if not isinstance(value, str) or not value.strip():
            self.fail(f"{key} must be a non-empty string, not {_type_name(value)}")
        return value

    def boolean(self, key: str, default: bool | None = None) -> bool:
        """``key`` as true or false (``default`` when absent)."""
        value = self._given(key, default)
        if not isinstance(value, bool):
            self.fail(f"{key} must be true or false, not {_type_name(value)}")
        return value

    def _given(self, key: str, default: object) -> object:
        """The value of ``key``, or ``default`` when the key is absent and a default is given."""
        return default if key not in self.data and default is not None else self.raw(key)

    def tables(self, key: str) -> list[Any]:
        """An array of tables (``[[key]]``); empty when absent."""
        value = self.data.get(key, [])
        if not isinstance(value, list):
            self.fail(f"{key} must be an array of tables ([[{key}]]), not {_type_name(value)}")
        return value
