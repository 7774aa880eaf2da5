"""Fixed-rate scheduling on absolute deadlines, with an injected clock.

Deadline ``k`` is ``t0 + k / rate_hz``, computed from the integer ``k``. A tick that starts
more than a period late is counted as missed and the schedule skips ahead to the next deadline
still in the future: the past is never replayed faster.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from motionkit.errors import InputError

_SPIN_S = 0.001  # the last stretch before a deadline is spun, not slept
# A modest real-time priority (1-99 on Linux): above every ordinary process, below the kernel's
# threaded interrupts (50), as a controller would run beside them. ros2_control's controller
# manager asks SCHED_FIFO too (its own default priority is 50). Measured here: the tripod at
# 200 Hz beside two CPU burners, 0 deadlines missed in 3,002 (214 missed without it).
REALTIME_PRIORITY = 20
_MCL_CURRENT, _MCL_FUTURE = 1, 2  # mlockall(2)'s flags (Linux)


@dataclass(frozen=True)
class Scheduling:
    """How the OS schedules a loop: ``policy`` ("SCHED_FIFO", or "SCHED_OTHER", the default),
    its real-time ``priority`` (0 for the default), whether its memory is locked (no page of it
    is swapped out under it), and, where less was had than asked, why."""

    policy: str
    priority: int = 0
    memory_locked: bool = False
    why: str = ""

    def __str__(self) -> str:
        if self.policy == "SCHED_FIFO":
            locked = "memory locked" if self.memory_locked else f"memory not locked ({self.why})"
            return f"real-time scheduling (SCHED_FIFO, priority {self.priority}), {locked}"
        return f"the default scheduling (SCHED_OTHER): {self.why}" if self.why else "the default scheduling"


def ask_realtime(priority: int = REALTIME_PRIORITY) -> Scheduling:
    """Ask the OS to run the calling thread under SCHED_FIFO at ``priority``, and lock the
    process's memory; what was had (threads it starts later inherit the policy: see
    :func:`leave_realtime`). Permitted on Linux to root, or with the capabilities CAP_SYS_NICE
    (and CAP_IPC_LOCK, or a large enough RLIMIT_MEMLOCK, for the memory); elsewhere the default."""
    import os

    setter = getattr(os, "sched_setscheduler", None)
    if setter is None:
        return Scheduling("SCHED_OTHER", why="this OS offers no SCHED_FIFO to Python")
    try:
        setter(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as err:
        return Scheduling(
            "SCHED_OTHER",
            why=f"SCHED_FIFO was refused ({err.strerror}): run as root or give the program the capability "
            "CAP_SYS_NICE for real-time scheduling",
        )
    return Scheduling("SCHED_FIFO", priority, *_lock_memory())


def _lock_memory() -> tuple[bool, str]:
    """Lock every page of the process, now and to come (mlockall); whether it was, and why not."""
    import ctypes
    import ctypes.util
    import os

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
        if libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) == 0:
            return True, ""
        return False, f"mlockall: {os.strerror(ctypes.get_errno())}"
    except (OSError, AttributeError) as err:
        return False, f"mlockall: {err}"


def leave_realtime() -> None:
    """The calling thread back to the default scheduling (a thread started by a real-time one,
    whose work is not the cycle's: planning, talking to the script)."""
    import os

    setter = getattr(os, "sched_setscheduler", None)
    if setter is not None and os.sched_getscheduler(0) != os.SCHED_OTHER:
        setter(0, os.SCHED_OTHER, os.sched_param(0))


@contextmanager
def quiet_collector() -> Iterator[None]:
    """Keep Python's full garbage collections out of a real-time loop. A full collection walks
    every tracked object (about 30,000 with numpy, the SDK and typer loaded: 12-14 ms on the
    development machine, three missed deadlines at 200 Hz); the objects alive when the loop
    starts are frozen out of it, and the loop's own short-lived ones go by reference counting."""
    gc.collect()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


class Clock(Protocol):
    """What the loop needs of time: the time now and a sleep until a time, seconds."""

    def now(self) -> float:
        """Seconds, monotonic."""

    def sleep_until(self, t_s: float) -> None:
        """Return at ``t_s`` (or at once if it has passed)."""


class MonotonicClock:
    """The real clock: sleep, then spin the last millisecond, to hit deadlines."""

    def now(self) -> float:
        """``time.monotonic()``."""
        return time.monotonic()

    def sleep_until(self, t_s: float) -> None:
        """Sleep until ``t_s``, the last stretch spun for precision."""
        rest = t_s - time.monotonic() - _SPIN_S
        if rest > 0:
            time.sleep(rest)
        while time.monotonic() < t_s:
            pass


class FakeClock:
    """Time that moves only when slept on (or when ``advance`` is called): for tests and
    fast-forward simulation. Sleeping on it costs nothing."""

    def __init__(self, start_s: float = 0.0) -> None:
        self.t_s = start_s

    def now(self) -> float:
        """The fake time."""
        return self.t_s

    def sleep_until(self, t_s: float) -> None:
        """Jump to ``t_s`` at once (never backwards)."""
        self.t_s = max(self.t_s, t_s)

    def advance(self, seconds: float) -> None:
        """Let ``seconds`` pass, as a slow cycle would."""
        self.t_s += seconds


class Spread:
    """How durations are spread, in constant memory however long a loop runs: counts in bins
    spaced evenly in log time from 1 us to 100 s (100 a decade, so a percentile is within 2.3 %
    of the true value; durations under 1 us count as 0), with the exact largest and the last."""

    _LOW_S = 1e-6
    _PER_DECADE = 100
    _BINS = 8 * _PER_DECADE + 2  # 0, the 8 decades, and everything beyond 100 s

    def __init__(self) -> None:
        self.counts = np.zeros(self._BINS, dtype=np.int64)
        self.count = 0
        self.max_s = 0.0
        self.last_s = math.nan

    def add(self, value_s: float) -> None:
        """One duration, seconds."""
        self.count += 1
        self.last_s = value_s
        self.max_s = max(self.max_s, value_s)
        if value_s < self._LOW_S:
            self.counts[0] += 1
        else:
            index = int(math.log10(value_s / self._LOW_S) * self._PER_DECADE) + 1
            self.counts[min(index, self._BINS - 1)] += 1

    def percentile(self, percent: float) -> float:
        """The duration that ``percent`` % of those added are at or below (the upper edge of its
        bin, and never above the largest); NaN before the first."""
        if not self.count:
            return math.nan
        index = int(np.searchsorted(np.cumsum(self.counts), percent / 100.0 * self.count))
        if index == 0:
            return 0.0
        edge = self._LOW_S * 10.0 ** (index / self._PER_DECADE)
        return float(min(edge, self.max_s))


_KEPT_SKIPS = 100


@dataclass
class LoopStats:
    """Tick timing, in constant memory: how late each tick started against its deadline, and
    the work each cycle did (from its start to its sleep), both as :class:`Spread`."""

    rate_hz: float
    lateness: Spread = field(default_factory=Spread)
    work: Spread = field(default_factory=Spread)
    missed: int = 0
    first_s: float = math.nan
    last_s: float = math.nan
    # the last skips ahead: (seconds since the start, deadlines skipped). One long pause (the machine
    # stopping the process) is one skip of many; a loop too slow for its rate, many small ones.
    skips: list[tuple[float, int]] = field(default_factory=list)
    skip_count: int = 0

    def record(self, deadline_s: float, started_s: float) -> None:
        """One tick: its deadline and when it started, seconds."""
        if not self.lateness.count:
            self.first_s = started_s
        self.last_s = started_s
        self.lateness.add(max(0.0, started_s - deadline_s))

    def skipped(self, at_s: float, deadlines: int) -> None:
        """A skip ahead of ``deadlines`` deadlines, ``at_s`` seconds since the start."""
        self.missed += deadlines
        self.skip_count += 1
        self.skips = [*self.skips[-(_KEPT_SKIPS - 1) :], (at_s, deadlines)]

    @property
    def cycles(self) -> int:
        """Ticks recorded."""
        return self.lateness.count

    @property
    def achieved_rate_hz(self) -> float:
        """Ticks a second from the first to the last."""
        span = self.last_s - self.first_s
        return (self.cycles - 1) / span if self.cycles > 1 and span > 0 else math.nan

    def jitter_s(self, percentile: float) -> float:
        """Each tick's start after its deadline, seconds."""
        return self.lateness.percentile(percentile)

    def summary(self) -> str:
        """Cycles, achieved rate, missed deadlines and lateness percentiles, in one line."""
        return (
            f"{self.cycles} cycles at {self.achieved_rate_hz:.1f} Hz (asked {self.rate_hz:g}); jitter "
            f"p50 {self.jitter_s(50) * 1e3:.3f} ms, p99 {self.jitter_s(99) * 1e3:.3f} ms, "
            f"max {self.lateness.max_s * 1e3:.3f} ms; {self.missed} missed"
            + (f" in {self.skip_count} skip(s)" if self.skip_count else "")
        )


class Schedule:
    """Yields ``(k, deadline_s)`` for a fixed rate, sleeping on ``clock`` until each deadline."""

    def __init__(self, clock: Clock, rate_hz: float) -> None:
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise InputError(f"rate_hz must be finite and > 0, got {rate_hz!r}")
        self.clock, self.rate_hz = clock, rate_hz
        self.t0 = clock.now()
        self.k = 0
        self.stats = LoopStats(rate_hz)

    def deadline(self, k: int) -> float:
        """The ``k``-th deadline, computed from ``k`` (no drift): ``t0 + k / rate_hz``."""
        return self.t0 + k / self.rate_hz

    def next(self) -> tuple[int, float]:
        """Wait for the next deadline; skip ahead past those already missed by a period."""
        now = self.clock.now()
        if now > self.deadline(self.k) + 1 / self.rate_hz:
            behind = math.floor((now - self.t0) * self.rate_hz) + 1
            self.stats.skipped(now - self.t0, behind - self.k)
            self.k = behind
        deadline = self.deadline(self.k)
        self.clock.sleep_until(deadline)
        self.stats.record(deadline, self.clock.now())
        k, self.k = self.k, self.k + 1
        return k, deadline
