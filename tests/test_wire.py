"""Packets on the wire: the e-manual's example packets, the SDK's own bytes, and fuzzed input."""

from __future__ import annotations

import time

import pytest
from dynamixel_sdk import PacketHandler
from hypothesis import given
from hypothesis import strategies as st

from motionkit.bus.dynamixel import protocol, wire

# Example packets of the ROBOTIS e-manual (Protocol 2.0 and 1.0 pages), both directions.
EMANUAL_2 = [
    ("ping id 1", wire.packet2(1, protocol.PING), "ff ff fd 00 01 03 00 01 19 4e"),
    (
        "ping status, model 1030, firmware 38",
        wire.packet2(1, protocol.STATUS, bytes([0x06, 0x04, 0x26]), error=0),
        "ff ff fd 00 01 07 00 55 00 06 04 26 65 5d",
    ),
    (
        "read 4 bytes at 132",
        wire.packet2(1, protocol.READ, bytes([0x84, 0, 4, 0])),
        "ff ff fd 00 01 07 00 02 84 00 04 00 1d 15",
    ),
    (
        "read status, 166",
        wire.packet2(1, protocol.STATUS, bytes([0xA6, 0, 0, 0]), error=0),
        "ff ff fd 00 01 08 00 55 00 a6 00 00 00 8c c0",
    ),
    (
        "write 512 at 116",
        wire.packet2(1, protocol.WRITE, bytes([0x74, 0, 0, 2, 0, 0])),
        "ff ff fd 00 01 09 00 03 74 00 00 02 00 00 ca 89",
    ),
    ("write status", wire.packet2(1, protocol.STATUS, error=0), "ff ff fd 00 01 04 00 55 00 a1 0c"),
    (
        "sync write 150 and 170 at 116",
        wire.packet2(0xFE, protocol.SYNC_WRITE, bytes([0x74, 0, 4, 0, 1, 0x96, 0, 0, 0, 2, 0xAA, 0, 0, 0])),
        "ff ff fd 00 fe 11 00 83 74 00 04 00 01 96 00 00 00 02 aa 00 00 00 82 87",
    ),
]
EMANUAL_1 = [
    ("ping id 1", wire.packet1(1, protocol.PING), "ff ff 01 02 01 fb"),
    ("read temperature", wire.packet1(1, protocol.READ, bytes([0x2B, 1])), "ff ff 01 04 02 2b 01 cc"),
    ("status, no error, 32", wire.packet1(1, 0, bytes([0x20]), error=0), "ff ff 01 03 00 20 db"),
]


@pytest.mark.parametrize(("what", "ours", "manual"), EMANUAL_2 + EMANUAL_1, ids=[c[0] for c in EMANUAL_2 + EMANUAL_1])
def test_the_e_manual_example_packets(what: str, ours: bytes, manual: str) -> None:
    assert ours.hex(" ") == manual


class CapturePort:
    """Just enough of a port for the SDK to hand us the bytes it would send."""

    def __init__(self) -> None:
        self.is_using = False
        self.sent = b""

    def clearPort(self) -> None:
        pass

    def writePort(self, packet: list[int]) -> int:
        self.sent = bytes(packet)
        return len(packet)

    def setPacketTimeout(self, length: int) -> None:
        pass


@pytest.mark.parametrize(
    ("build", "params"),
    [
        (lambda ph, port: ph.readTx(port, 7, 0xFFFD, 4), (7, protocol.READ, bytes([0xFD, 0xFF, 4, 0]))),
        (
            lambda ph, port: ph.regWriteTxOnly(port, 2, 116, 2, [0x10, 0x20]),
            (2, protocol.REG_WRITE, bytes([116, 0, 0x10, 0x20])),
        ),
        (lambda ph, port: ph.action(port, 0xFE), (0xFE, protocol.ACTION, b"")),
    ],
)
def test_our_packets_are_the_sdks_byte_for_byte(build: object, params: tuple[int, int, bytes]) -> None:
    port, handler = CapturePort(), PacketHandler(2.0)
    build(handler, port)  # type: ignore[operator]
    assert port.sent == wire.packet2(*params)


def test_the_sdks_unstuffed_packets_still_parse() -> None:
    # dynamixel-sdk 4.1's addStuffing builds the stuffed packet but txPacket ignores its return
    # value, so data holding FF FF FD goes out unstuffed; our parser (as a servo's) takes it
    port, handler = CapturePort(), PacketHandler(2.0)
    handler.writeTxOnly(port, 3, 116, 4, [0xFF, 0xFF, 0xFD, 0x00])
    data = bytes([116, 0, 0xFF, 0xFF, 0xFD, 0x00])
    assert port.sent == wire.packet2(3, protocol.WRITE, data, stuffed=False)
    assert wire.packet2(3, protocol.WRITE, data).count(b"\xff\xff\xfd\xfd") == 1  # the e-manual's stuffing
    (packet,) = wire.Parser2().feed(port.sent)
    assert isinstance(packet, wire.Packet) and packet.params == data


def test_parsing_gives_back_what_was_built() -> None:
    data = wire.packet2(5, protocol.WRITE, b"\x74\x00\xff\xff\xfd\x00") + wire.packet2(
        6, protocol.STATUS, b"\x01", error=0x80
    )
    instruction = wire.Parser2().feed(data[: len(data) // 2])
    assert instruction == [] or isinstance(instruction[0], wire.Packet)
    packets = wire.Parser2().feed(data)
    assert isinstance(packets[0], wire.Packet) and packets[0].params == b"\x74\x00\xff\xff\xfd\x00"
    status = wire.Parser2(status=True).feed(data[len(packets[0].raw) :])
    assert isinstance(status[0], wire.Packet) and status[0].error == 0x80 and status[0].params == b"\x01"
    one = wire.Parser1().feed(b"\x00\xff" + wire.packet1(4, protocol.WRITE, b"\x1e\x00\x02"))
    assert isinstance(one[0], wire.Packet) and one[0].servo_id == 4 and one[0].params == b"\x1e\x00\x02"


def test_a_corrupt_packet_is_reported_and_the_next_one_still_parses() -> None:
    good = wire.packet2(1, protocol.PING)
    bad = good[:-1] + bytes([good[-1] ^ 0xFF])
    out = wire.Parser2().feed(bad + good)
    assert isinstance(out[0], wire.Corrupt) and out[0].servo_id == 1
    assert isinstance(out[-1], wire.Packet) and out[-1].instruction == protocol.PING


@given(noise=st.binary(max_size=400), cut=st.integers(0, 400))
def test_parsers_never_crash_or_hang_and_resynchronise(noise: bytes, cut: int) -> None:
    valid2 = wire.packet2(9, protocol.READ, b"\x84\x00\x04\x00")
    valid1 = wire.packet1(9, protocol.READ, b"\x24\x02")
    for parser, valid in ((wire.Parser2(), valid2), (wire.Parser1(), valid1)):
        start = time.perf_counter()
        stream = noise[:cut] + valid + noise[cut:] + valid
        out = []
        for k in range(0, len(stream), 7):  # arriving in pieces
            out += parser.feed(stream[k : k + 7])
        out += parser.idle()  # then the line goes quiet
        assert time.perf_counter() - start < 2.0  # bounded, whatever the bytes
        good = [p for p in out if isinstance(p, wire.Packet) and p.raw == valid]
        assert good, "the valid packet after the noise was not found"
        assert len(parser.buffer) <= len(stream)


class ScriptedPort:
    """A port that answers the SDK's reads from a script of bytes, then times out."""

    def __init__(self, data: bytes) -> None:
        self.data, self.is_using, self.polls = bytearray(data), True, 0

    def readPort(self, length: int) -> list[int]:
        self.polls += 1
        chunk = bytes(self.data[: min(length, 5)])
        del self.data[: len(chunk)]
        return list(chunk)

    def isPacketTimeout(self) -> bool:
        return self.polls > 5000  # a bounded stand-in for the SDK's clock


@given(noise=st.binary(max_size=300))
def test_the_sdks_status_parser_survives_noise_and_finds_the_packet(noise: bytes) -> None:
    status = wire.packet2(3, protocol.STATUS, b"\x2a\x00", error=0)
    for data in (noise, noise + status):
        port = ScriptedPort(data)
        packet, result = PacketHandler(2.0).rxPacket(port, False)
        assert result in (0, -3001, -3002)  # success, timeout or corrupt: never an exception
        assert port.polls <= 5001 + len(data)  # bounded
        if result == 0:  # what it found is a whole, valid status packet
            assert bytes(packet[:4]) == wire.HEADER2 and wire.crc16(bytes(packet[:-2])) == int.from_bytes(
                bytes(packet[-2:]), "little"
            )
    if b"\xff\xff\xfd" not in noise:  # nothing in the noise can pass for a header: the status is found
        assert (result, bytes(packet)) == (0, status)
