"""The Dynamixel layer: the protocol's facts (:mod:`.protocol`), packets on the wire
(:mod:`.wire`), the SDK's port and packet handler as typed Protocols (:mod:`.port`), real servos
through the official dynamixel-sdk (:class:`DynamixelBus`, in :mod:`.bus`) and who answers on a
port (:mod:`.scan`).

``DynamixelBus`` and its helpers are imported on first use, so that the protocol's facts cost a
command nothing more than themselves.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from motionkit.bus.dynamixel.bus import DynamixelBus, describe_hardware_error, latency_timer_ms

_LAZY = ("DynamixelBus", "describe_hardware_error", "latency_timer_ms")


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        from motionkit.bus.dynamixel import bus

        return getattr(bus, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["DynamixelBus", "describe_hardware_error", "latency_timer_ms"]
