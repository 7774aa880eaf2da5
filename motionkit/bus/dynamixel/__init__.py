"""The Dynamixel layer: the protocol's facts (:mod:`.protocol`), packets on the wire
(:mod:`.wire`), joint angles as servo ticks (:mod:`.codec`), real servos through the official
dynamixel-sdk (:class:`DynamixelBus`, in :mod:`.bus`) and who answers on a port (:mod:`.scan`).
"""

from __future__ import annotations

from motionkit.bus.dynamixel.bus import DynamixelBus, describe_hardware_error, latency_timer_ms

__all__ = ["DynamixelBus", "describe_hardware_error", "latency_timer_ms"]
