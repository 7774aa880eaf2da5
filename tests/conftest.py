"""Shared fixtures and hypothesis profiles.

CI runs the ``ci`` profile: derandomised, so a CI run is repeatable and a red one is a real
failure, never a lucky draw. Locally the default profile explores new examples each run.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    derandomize=True,
    deadline=None,
    max_examples=60,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", deadline=None, max_examples=100, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else os.environ.get("HYPOTHESIS_PROFILE", "dev"))


@pytest.fixture(autouse=True)
def patient_sdk(monkeypatch: pytest.MonkeyPatch) -> None:
    """The SDK waits for an answer 2 x LATENCY_TIMER + 2 ms (34 ms: a USB adapter's 16 ms latency
    timer, twice). The emulator is a process on the same machine, and a loaded machine (a busy
    core, a hypervisor that takes the CPU) can stop it for longer than that. Tests assert on what
    was answered, never on how fast, so they give it 100 ms instead; the player's timing is
    measured by ``motionkit bench play``, not here."""
    from dynamixel_sdk import port_handler

    monkeypatch.setattr(port_handler, "LATENCY_TIMER", 100)
    monkeypatch.setenv("MOTIONKIT_LATENCY_TIMER_MS", "100")  # and in the processes tests start


@pytest.fixture(autouse=True)
def emulator_tests_are_marked_realtime(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> None:
    """A test that starts the emulator runs on the wall clock: it must be marked ``realtime``, so
    ``-m "not realtime"`` leaves out every one of them. An unmarked one fails here, saying so."""
    if request.node.get_closest_marker("realtime") is not None:
        return
    from motionkit.emulator import Emulator

    def refuse(self: Emulator) -> Emulator:
        raise AssertionError(f"{request.node.nodeid} starts the emulator: mark it @pytest.mark.realtime")

    monkeypatch.setattr(Emulator, "__enter__", refuse)


def pytest_configure(config: pytest.Config) -> None:
    from tests.lanes import lower_the_batch_workers_priority

    lower_the_batch_workers_priority(config)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Every real-time test in the group the clock lane runs (tests/lanes.py)."""
    for item in items:
        if item.get_closest_marker("realtime") is not None:
            item.add_marker(pytest.mark.xdist_group("realtime"))


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config: pytest.Config, log: object) -> object | None:
    """With ``--dist loadgroup``, the two lanes of tests/lanes.py."""
    if config.getoption("dist", None) != "loadgroup":
        return None
    from tests.lanes import RealtimeLane

    return RealtimeLane(config, log)
