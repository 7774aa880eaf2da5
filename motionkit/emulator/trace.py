"""The emulator's trace: each instruction packet received, decoded into a JSON-ready record."""

from __future__ import annotations

from motionkit.bus.dynamixel import protocol, wire


def decode(packet: wire.Packet | wire.Corrupt, version: int) -> dict[str, object]:
    """A trace record's fields for one instruction packet."""
    if isinstance(packet, wire.Corrupt):
        return {"corrupt": True, "id": packet.servo_id, "raw": packet.raw.hex()}
    record: dict[str, object] = {
        "id": packet.servo_id,
        "instruction": protocol.INSTRUCTION_NAMES.get(packet.instruction, f"0x{packet.instruction:02x}"),
    }
    params = packet.params
    if packet.instruction == protocol.SYNC_WRITE and len(params) >= (4 if version == 2 else 2):
        head = 4 if version == 2 else 2
        address = int.from_bytes(params[:2], "little") if version == 2 else params[0]
        length = int.from_bytes(params[2:4], "little") if version == 2 else params[1]
        values = {}
        for at in range(head, len(params) - length, length + 1):
            values[str(params[at])] = int.from_bytes(params[at + 1 : at + 1 + length], "little", signed=length == 4)
        record.update({"address": address, "length": length, "values": values})
    elif packet.instruction == protocol.WRITE and params:
        split = 2 if version == 2 else 1
        record.update({"address": int.from_bytes(params[:split], "little"), "data": params[split:].hex()})
    elif params:
        record["params"] = params.hex()
    return record
