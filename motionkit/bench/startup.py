"""``motionkit bench import``: what ``import motionkit`` costs a script, beside what ``import
numpy`` (which it needs) costs, each in fresh interpreters of this Python, in the same run.

Each statement runs once to warm the caches (and write the bytecode, which an installed
package has), then ``runs`` times; the median is reported. The target is a ratio to numpy's,
so a slow or loaded machine moves both alike: at most 100 ms where numpy takes 70.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
from dataclasses import dataclass

from motionkit.bench.report import table, verdict

RATIO_TARGET = 100 / 70  # import motionkit against import numpy
_TIMED = "import time; t = time.perf_counter(); {}; print(time.perf_counter() - t)"


@dataclass(frozen=True)
class ImportRow:
    """One statement's import time in fresh interpreters: the median and the spread, seconds."""

    statement: str
    median_s: float
    low_s: float
    high_s: float


def _once(statement: str, env: dict[str, str]) -> float:
    done = subprocess.run(
        [sys.executable, "-c", _TIMED.format(statement)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=True,
    )
    return float(done.stdout.strip())


def import_rows(runs: int = 9) -> list[ImportRow]:
    """``import numpy`` (the reference), ``import motionkit`` and the command line's own import,
    each ``runs`` times after one warm-up."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}  # as an installed package runs
    rows = []
    for statement in ("import numpy", "import motionkit", "import motionkit.cli"):
        _once(statement, env)
        times = [_once(statement, env) for _ in range(runs)]
        rows.append(ImportRow(statement, statistics.median(times), min(times), max(times)))
    return rows


def import_met(rows: list[ImportRow]) -> bool:
    """Whether ``import motionkit`` took at most RATIO_TARGET times ``import numpy``."""
    by = {r.statement: r for r in rows}
    return by["import motionkit"].median_s <= RATIO_TARGET * by["import numpy"].median_s


def render_import(rows: list[ImportRow]) -> str:
    """The rows as a table, each against numpy's, and the verdict."""
    numpy = rows[0].median_s
    cells = [
        (
            r.statement,
            f"{r.median_s * 1e3:.1f}",
            f"{r.low_s * 1e3:.1f}..{r.high_s * 1e3:.1f}",
            f"{r.median_s / numpy:.2f}",
        )
        for r in rows
    ]
    note = (
        f"target: import motionkit <= {RATIO_TARGET:.2f} x import numpy (100 ms where numpy takes 70): "
        f"{verdict(import_met(rows))}"
    )
    return table(("statement", "median ms", "range ms", "x numpy"), cells, notes=[note])
