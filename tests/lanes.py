"""Two lanes for pytest-xdist: the real-time tests one after another on the first worker, the rest
on the others, which run at a lower CPU priority.

A real-time test (marked ``realtime``: servos, the emulator, a loop on the wall clock) is judged
by what the loop sent, and the player rightly ends a session in its overload fault when the host
starves it ("the host cannot keep 200 Hz"). So no two of them run at once, and the tests beside
them, which only compute, yield the CPU to them: on a loaded machine (two CPU burners beside
the suite) the real-time lane sees what it would see running alone. Used with
``pytest -n 2 --dist loadgroup``; the workers send each test's ``xdist_group``, and conftest
puts every real-time test in the group ``realtime``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import pytest
from xdist.scheduler import LoadScheduling
from xdist.workermanage import WorkerController

GROUP = "realtime"
CLOCK_WORKER = "gw0"  # the lane of the real-time tests
BATCH_NICENESS = 10  # the other workers' CPU weight: a tenth of a normal process's


def lower_the_batch_workers_priority(config: pytest.Config) -> None:
    """Called on each worker as it starts: every worker but the clock lane's runs niced."""
    workerinput = getattr(config, "workerinput", None)
    if (
        workerinput is not None
        and workerinput["workerid"] != CLOCK_WORKER
        and config.getoption("dist", None) == "loadgroup"
    ):
        os.nice(BATCH_NICENESS)


class RealtimeLane(LoadScheduling):
    """Load scheduling, but the tests of group ``realtime`` go to the clock worker alone, in their
    order, two at a time (a worker runs a test once it knows the next); the clock worker takes
    the other tests only when its own are done, and the others never take a real-time one."""

    def __init__(self, config: pytest.Config, log: object | None = None) -> None:
        super().__init__(config, log)  # type: ignore[arg-type]
        self.groups: list[str | None] = []
        self.clock_pending: list[int] = []

    def add_node_collection(
        self, node: WorkerController, collection: Sequence[str], group_names: Sequence[str | None] | None = None
    ) -> None:
        if group_names is not None and not self.groups:
            self.groups = list(group_names)
        super().add_node_collection(node, collection)

    @property
    def tests_finished(self) -> bool:
        return not self.clock_pending and bool(super().tests_finished)

    @property
    def has_pending(self) -> bool:
        return bool(self.clock_pending) or bool(super().has_pending)

    def _clock(self) -> WorkerController | None:
        return next((n for n in self.nodes if n.gateway.id == CLOCK_WORKER), None)

    def schedule(self) -> None:
        assert self.collection_is_completed
        if self.collection is None:
            if not self._check_nodes_have_same_collection():
                self.log("**Different tests collected, aborting run**")
                return
            self.collection = next(iter(self.node2collection.values()))
            every = range(len(self.collection))
            if self._clock() is None:  # no clock lane (a worker restarted): one lane as usual
                self.pending[:] = every
            else:
                self.clock_pending = [i for i in every if i < len(self.groups) and self.groups[i] == GROUP]
                self.pending[:] = [i for i in every if i >= len(self.groups) or self.groups[i] != GROUP]
        for node in self.nodes:
            self.check_schedule(node)

    def check_schedule(self, node: WorkerController, duration: float = 0) -> None:
        if node.shutting_down:
            return
        queue = self.clock_pending if node is self._clock() and self.clock_pending else self.pending
        if not queue:
            node.shutdown()  # it runs what it holds, then ends
            return
        wanted = 2 - len(self.node2pending[node])
        if wanted > 0:
            sent, queue[:wanted] = queue[:wanted], []
            self.node2pending[node].extend(sent)
            node.send_runtest_some(sent)

    def remove_node(self, node: WorkerController) -> str | None:
        """A worker that crashed: its tests go back to the queue they came from."""
        pending = self.node2pending.pop(node)
        if not pending:
            return None
        assert self.collection is not None
        crashed = self.collection[pending.pop(0)]
        clock = node.gateway.id == CLOCK_WORKER
        (self.clock_pending if clock else self.pending)[:0] = pending
        if clock:  # no clock lane any more: the real-time tests left run on whoever is there
            self.pending[:0], self.clock_pending = self.clock_pending, []
        for other in self.nodes:
            self.check_schedule(other)
        return crashed
