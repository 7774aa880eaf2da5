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

from motionkit.errors import ProfileError

_MISSING: Any = object()


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """Parse a TOML file, turning every way it can fail into one clear line."""
    if not path.exists():
        raise ProfileError(str(path), f"{what} not found")
    if not path.is_file():
        raise ProfileError(str(path), f"{what} is not a file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as err:
        raise ProfileError(str(path), f"not UTF-8 text (byte {err.start})") from None
    except OSError as err:
        raise ProfileError(str(path), f"cannot read: {err.strerror}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ProfileError(str(path), f"not valid TOML: {err}") from None


def suggest(key: str, known: Iterable[str]) -> str:
    """' (did you mean ...?)' for the nearest of ``known`` to ``key``, or ''."""
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _type_name(value: object) -> str:
    return {bool: "a boolean", str: "a string", list: "an array", dict: "a table"}.get(
        type(value), f"a {type(value).__name__}"
    )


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
        """``value`` (called ``label`` in messages) as a finite float; fails on booleans, strings, NaN and infinity."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(f"{label} must be a number, not {_type_name(value)}", joint)
        if not math.isfinite(value):
            self.fail(f"{label} is {value}; numbers must be finite", joint)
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
        """``key`` as a whole number (``default`` when absent)."""
        value = self._given(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(f"{key} must be a whole number, not {_type_name(value)} ({value!r})")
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
