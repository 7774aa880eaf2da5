"""Turning what a caller passes into numbers, with an :class:`~motionkit.errors.InputError` that
names the argument when it cannot be (a string, a ragged list), instead of numpy's own error."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from motionkit.errors import InputError


def float_array(values: Any, name: str, error: type[InputError] = InputError) -> NDArray[np.float64]:
    """``values`` as a float64 array; ``error`` naming ``name`` when they are not numbers."""
    try:
        return np.asarray(values, dtype=np.float64)
    except OverflowError:  # an int beyond any float: 10**400
        raise error(f"{name} must be numbers a float can hold, got {_brief(values)}") from None
    except (TypeError, ValueError) as err:
        raise error(f"{name} must be numbers (an array of them), got {_brief(values)}: {err}") from None


def real(value: Any, name: str, error: type[InputError] = InputError) -> float:
    """``value`` as a float; ``error`` naming ``name`` when it is not a number."""
    if isinstance(value, bool):
        raise error(f"{name} must be a number, got {value!r}")
    try:
        return float(value)
    except OverflowError:
        raise error(f"{name} must be a number a float can hold, got {_brief(value)}") from None
    except (TypeError, ValueError):
        raise error(f"{name} must be a number, got {_brief(value)}") from None


def _brief(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
