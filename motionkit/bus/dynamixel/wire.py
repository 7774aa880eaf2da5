"""Dynamixel packets on the wire: Protocol 2.0 (CRC-16, byte stuffing) and Protocol 1.0 (checksum).

Both directions, for the emulator (which parses instructions and writes status packets) and for
tests (which check our bytes against the e-manual's example packets and the SDK's). Parsers are
incremental: feed bytes as they arrive, take whole packets out; garbage and corrupt packets are
skipped by resynchronising on the next header, so no input can hang or crash them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterable
from dataclasses import dataclass

from motionkit.bus.dynamixel.protocol import STATUS

HEADER2 = b"\xff\xff\xfd\x00"
HEADER1 = b"\xff\xff"
MAX_PACKET = 1024 + 16  # the SDK's RXPACKET_MAX_LEN, plus the header
MAX_PACKET_1 = 143  # the AX series' receive buffer (e-manual, AX-12A)


def _crc_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else crc << 1
        table.append(crc & 0xFFFF)
    return table


_CRC_TABLE = _crc_table()


def crc16(data: Iterable[int], crc: int = 0) -> int:
    """CRC-16 of Protocol 2.0 (polynomial 0x8005, initial 0, not reflected)."""
    for byte in data:
        crc = ((crc << 8) ^ _CRC_TABLE[((crc >> 8) ^ byte) & 0xFF]) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """Insert 0xFD after every FF FF FD inside a packet body, so it cannot pass for a header."""
    out = bytearray()
    run = 0
    for byte in body:
        out.append(byte)
        if byte == 0xFF:
            run += 1
        elif byte == 0xFD and run >= 2:
            out.append(0xFD)
            run = 0
        else:
            run = 0
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    """A packet body with its byte stuffing taken out (FF FF FD FD back to FF FF FD)."""
    return body.replace(b"\xff\xff\xfd\xfd", b"\xff\xff\xfd")


def packet2(
    servo_id: int, instruction: int, params: bytes = b"", error: int | None = None, stuffed: bool = True
) -> bytes:
    """A Protocol 2.0 instruction packet, or a status packet when ``error`` is given."""
    body = bytes([instruction]) + (bytes([error]) if error is not None else b"") + params
    if stuffed:
        body = stuff(body)
    head = HEADER2 + bytes([servo_id]) + (len(body) + 2).to_bytes(2, "little")
    crc = crc16(head + body)
    return head + body + crc.to_bytes(2, "little")


def packet1(servo_id: int, instruction: int, params: bytes = b"", error: int | None = None) -> bytes:
    """A Protocol 1.0 packet: FF FF ID LENGTH INSTRUCTION|ERROR PARAMS CHECKSUM."""
    code = error if error is not None else instruction
    body = bytes([servo_id, len(params) + 2, code]) + params
    return HEADER1 + body + bytes([(~sum(body)) & 0xFF])


@dataclass(frozen=True)
class Packet:
    """A parsed packet. ``params`` are unstuffed; ``error`` is set for status packets only."""

    protocol: int
    servo_id: int
    instruction: int
    params: bytes
    error: int | None = None
    raw: bytes = b""


@dataclass(frozen=True)
class Corrupt:
    """Bytes that looked like a packet for ``servo_id`` but failed their CRC or checksum."""

    servo_id: int
    raw: bytes


class _Incremental(ABC):
    """A byte buffer fed as bytes arrive; ``status=True`` parses status packets (an error byte).

    One loop for both protocols: find a header, ask the protocol how long the packet is (or that
    this is no header after all), wait for the rest, check it, and take it out; a packet that
    fails its check is reported and the search goes on from the next byte, so a real header
    inside it is still found."""

    header: bytes  # the bytes a packet starts with
    id_at: int  # where the packet's id is

    def __init__(self, status: bool = False) -> None:
        self.buffer = bytearray()
        self.status = status

    @abstractmethod
    def _size(self) -> int | None:
        """The whole packet's size at the start of the buffer: None until more bytes come, -1
        where what looked like a header is not one."""

    @abstractmethod
    def _valid(self, raw: bytes) -> bool:
        """Whether a packet's CRC (checksum) is right."""

    @abstractmethod
    def _packet(self, raw: bytes) -> Packet | None:
        """A checked packet's fields (None: too short to be what it says)."""

    def feed(self, data: bytes) -> list[Packet | Corrupt]:
        """Take bytes as they arrive; return the whole packets (and corrupt ones) now complete."""
        self.buffer += data
        out: list[Packet | Corrupt] = []
        while True:
            start = self.buffer.find(self.header)
            if start < 0:
                # a header may straddle the next read
                del self.buffer[: max(0, len(self.buffer) - (len(self.header) - 1))]
                return out
            del self.buffer[:start]
            total = self._size()
            if total is None:
                return out
            if total < 0 or (len(self.buffer) >= total and not self._valid(bytes(self.buffer[:total]))):
                if total > 0:
                    raw = bytes(self.buffer[:total])
                    out.append(Corrupt(raw[self.id_at], raw))
                del self.buffer[0]  # resynchronise: the real header may be inside
                continue
            if len(self.buffer) < total:
                return out
            raw = bytes(self.buffer[:total])
            del self.buffer[:total]
            packet = self._packet(raw)
            if packet is not None:
                out.append(packet)

    def idle(self) -> list[Packet | Corrupt]:
        """The line went quiet: a partial packet in the buffer will never complete (its length
        byte was noise). Drop it byte by byte, re-scanning, until what is left could still be a
        packet's start."""
        out: list[Packet | Corrupt] = []
        while len(self.buffer) > 1:
            del self.buffer[0]
            out += self.feed(b"")
        return out


class Parser2(_Incremental):
    """Incremental Protocol 2.0 parser; ``status=True`` for status packets (an error byte)."""

    header = HEADER2[:3]
    id_at = 4

    def _size(self) -> int | None:
        if len(self.buffer) < 7:
            return None
        if self.buffer[3] != 0x00:  # FF FF FD FD is stuffing, anything else is not a header
            return -1
        length = int.from_bytes(self.buffer[5:7], "little")
        return 7 + length if length >= 3 and length + 7 <= MAX_PACKET else -1

    def _valid(self, raw: bytes) -> bool:
        return crc16(raw[:-2]) == int.from_bytes(raw[-2:], "little")

    def _packet(self, raw: bytes) -> Packet | None:
        body = unstuff(raw[7:-2])
        if self.status:
            return Packet(2, raw[4], body[0], bytes(body[2:]), body[1], raw) if len(body) >= 2 else None
        return Packet(2, raw[4], body[0], bytes(body[1:]), None, raw)


class Parser1(_Incremental):
    """Incremental Protocol 1.0 parser (instruction packets, or status packets)."""

    header = HEADER1
    id_at = 2

    def _size(self) -> int | None:
        if len(self.buffer) < 4:
            return None
        if self.buffer[2] == 0xFF:  # FF FF FF: the header starts one byte later
            return -1
        length = self.buffer[3]
        return 4 + length if length >= 2 and length + 4 <= MAX_PACKET_1 else -1

    def _valid(self, raw: bytes) -> bool:
        return (~sum(raw[2:-1])) & 0xFF == raw[-1]

    def _packet(self, raw: bytes) -> Packet | None:
        code, params = raw[4], bytes(raw[5:-1])
        if self.status:
            return Packet(1, raw[2], STATUS, params, code, raw)
        return Packet(1, raw[2], code, params, None, raw)
