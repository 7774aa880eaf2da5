"""The loop asks for the machine's help (DESIGN.md, invariant 12): the live robot's loop thread
runs under SCHED_FIFO where the OS permits it, its planning thread under the default, and the
robot says which it got; ``realtime=False`` leaves all of it at the default. Judged from what
the kernel says of each thread (/proc), not from what the code believes."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

import motionkit as mk
from motionkit.scheduler import REALTIME_PRIORITY
from tests.paths import PAN_TILT

pytestmark = [
    pytest.mark.realtime,
    pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads the threads' policies from /proc"),
]
_FIFO = 1  # SCHED_FIFO, as /proc/<pid>/task/<tid>/stat gives a thread's policy


def _policies(pid: int) -> dict[str, int]:
    """Each thread of the process ``pid``: its name and its scheduling policy."""
    out = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        stat = (task / "stat").read_text()
        name = stat[stat.index("(") + 1 : stat.rindex(")")]
        fields = stat[stat.rindex(")") + 2 :].split()
        out[f"{name} {task.name}"] = int(fields[38])  # field 41 of stat(5), counted after the name
    return out


def _permitted() -> bool:
    """Whether this process may ask SCHED_FIFO (asked of a thread of its own, then given back)."""
    import threading

    got: list[bool] = []

    def ask() -> None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(REALTIME_PRIORITY))
            got.append(True)
        except OSError:
            got.append(False)

    thread = threading.Thread(target=ask)  # a thread that ends at once: the process stays as it was
    thread.start()
    thread.join()
    return got[0]


def test_the_loop_thread_runs_real_time_where_permitted_and_the_planner_does_not() -> None:
    with mk.connect(PAN_TILT, port="sim") as head:
        said = head.state().scheduling
        policies = _policies(head._process.pid)
        head.goto(pose_deg={"pan": 5.0}).wait(10.0)
    main = [p for name, p in policies.items() if name.split()[1] == str(head._process.pid)]
    others = [p for name, p in policies.items() if name.split()[1] != str(head._process.pid)]
    if _permitted():
        assert said.startswith("real-time scheduling (SCHED_FIFO, priority 20)"), said
        assert main == [_FIFO], policies  # the loop's thread
        assert others and all(p != _FIFO for p in others), policies  # the planner and the rest
    else:
        assert said.startswith("the default scheduling (SCHED_OTHER): SCHED_FIFO was refused"), said
        assert all(p != _FIFO for p in policies.values()), policies


def test_realtime_false_leaves_every_thread_at_the_default() -> None:
    with mk.connect(PAN_TILT, port="sim", realtime=False) as head:
        said = head.state().scheduling
        policies = _policies(head._process.pid)
    assert said == "the default scheduling (SCHED_OTHER): turned off"
    assert all(p != _FIFO for p in policies.values()), policies
    assert os.sched_getscheduler(0) != _FIFO  # and nothing leaked into the script's own process
