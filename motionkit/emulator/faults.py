"""What the emulator does wrong on purpose (faults on demand), and what it sends back."""

from __future__ import annotations

import random
from dataclasses import dataclass, field


@dataclass
class Faults:
    """Faults to inject. Dropped, corrupted and late replies and silent ids act from ``from_s``
    (the emulator's time) on; ``hardware_errors`` are (servo id, error bits, seconds after
    ``from_s``) to raise; ``watchdog_trips`` are (servo id, seconds after ``from_s``) at which that
    servo's armed Bus Watchdog trips as if the line had lost its goals for longer than its period
    (an adapter that stalls with the host's writes in it). A late reply comes ``late_s`` after it
    was due: past the host's timeout, it meets the host's next instruction (as a servo, or a
    machine, that stalls would)."""

    drop_fraction: float = 0.0
    corrupt_fraction: float = 0.0
    silent_ids: frozenset[int] = frozenset()
    hardware_errors: tuple[tuple[int, int, float], ...] = ()
    seed: int = 0
    from_s: float = 0.0
    late_fraction: float = 0.0
    late_s: float = 0.05
    watchdog_trips: tuple[tuple[int, float], ...] = ()
    rng: random.Random = field(init=False)

    def __post_init__(self) -> None:
        self.rng = random.Random(self.seed)


@dataclass(frozen=True)
class Reply:
    """A status packet to send ``delay_s`` after the instruction has fully arrived."""

    servo_id: int
    delay_s: float
    data: bytes
