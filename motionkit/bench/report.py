"""How every benchmark reports: one table printer, one word for a target, one way to write
times and shares. A table is plain text, its columns as wide as their widest cell; the first
columns (names) are aligned left, the figures right."""

from __future__ import annotations

import math
from collections.abc import Sequence


def table(head: Sequence[str], rows: Sequence[Sequence[object]], align: str = "l", notes: Sequence[str] = ()) -> str:
    """``head`` and ``rows`` (cells as they are to be printed) as columns two spaces apart,
    each as wide as its widest cell. ``align`` gives each column's alignment, ``l`` or ``r``
    (names left, figures right); columns beyond it are right-aligned. ``notes`` follow below."""
    cells = [[str(c) for c in head], *([str(c) for c in row] for row in rows)]
    short = next((k for k, row in enumerate(cells) if len(row) != len(head)), None)
    if short is not None:  # a renderer's bug
        raise ValueError(f"row {short - 1} has {len(cells[short])} cells, the head {len(head)}")
    widths = [max(len(row[k]) for row in cells) for k in range(len(head))]
    sides = align.ljust(len(head), "r")
    lines = []
    for row in cells:
        lines.append(
            "  ".join(c.ljust(w) if a == "l" else c.rjust(w) for c, w, a in zip(row, widths, sides, strict=True))
        )
    return "\n".join([*(line.rstrip() for line in lines), *notes])


def verdict(met: bool | None) -> str:
    """A target's outcome in one word: ``met``, ``MISSED``, or ``n/a`` (not measured)."""
    return {True: "met", False: "MISSED", None: "n/a"}[met]


def format_time(seconds: float | None) -> str:
    """Microseconds below a millisecond, else milliseconds; ``n/a`` for None."""
    if seconds is None:
        return "n/a"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.2f} us"
    return f"{seconds * 1e3:.2f} ms"


def microseconds(seconds: float) -> str:
    """Whole microseconds, e.g. ``412 us``."""
    return f"{seconds * 1e6:.0f} us"


def percent(fraction: float) -> str:
    """A fraction as a percentage with one decimal; '-' for NaN (not measured)."""
    return "-" if math.isnan(fraction) else f"{fraction:.1%}"
