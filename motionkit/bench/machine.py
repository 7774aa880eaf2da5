"""What the machine does beside a benchmark: the CPU time a hypervisor keeps from it."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    pass


def cpu_jiffies(line: str | None = None) -> tuple[int, int] | None:
    """(stolen, all) CPU time of every CPU since boot, in jiffies, from the first line of
    /proc/stat (or ``line``): "steal" is the time a virtual machine's CPUs were ready to run and
    the hypervisor ran something else. None where there is no such file (not Linux)."""
    if line is None:
        try:
            with open("/proc/stat", encoding="ascii") as stat:
                line = stat.readline()
        except OSError:
            return None
    fields = line.split()
    if len(fields) < 9 or fields[0] != "cpu":
        return None
    counts = [int(v) for v in fields[1:9]]  # user nice system idle iowait irq softirq steal (guest is in user)
    return counts[7], sum(counts)


def stolen_since(start: tuple[int, int] | None) -> float:
    """The share of all CPU time the hypervisor kept from this machine since ``start`` (a
    :func:`cpu_jiffies` reading); nan where it cannot be told."""
    end = cpu_jiffies()
    if start is None or end is None or end[1] <= start[1]:
        return math.nan
    return (end[0] - start[0]) / (end[1] - start[1])
