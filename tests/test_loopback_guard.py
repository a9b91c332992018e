"""The loopback guard recognises an RTPS datagram in a raw frame and ignores other traffic."""

from __future__ import annotations

import struct

from tests.support.loopback_guard import flow_ports, rtps_destination


def ipv4_udp_frame(payload: bytes, destination: bytes = bytes([239, 255, 0, 1]), port: int = 7400) -> bytes:
    ethernet = b"\x01\x00\x5e\x7f\x00\x01" + b"\x02\x00\x00\x00\x00\x01" + struct.pack("!H", 0x0800)
    ip = bytes([0x45, 0]) + struct.pack("!HHHBBH", 20 + 8 + len(payload), 0, 0, 1, 17, 0)
    ip += bytes([10, 0, 0, 2]) + destination
    udp = struct.pack("!HHHH", 40000, port, 8 + len(payload), 0)
    return ethernet + ip + udp + payload


def test_rtps_datagram_is_recognised() -> None:
    assert rtps_destination(ipv4_udp_frame(b"RTPS\x02\x03" + bytes(14))) == "239.255.0.1:7400"


def test_other_udp_and_short_frames_are_ignored() -> None:
    assert rtps_destination(ipv4_udp_frame(b"DNS?" + bytes(14))) is None
    assert rtps_destination(b"\x00" * 10) is None


def test_flow_ports_reads_udp_endpoints() -> None:
    assert flow_ports(ipv4_udp_frame(b"DNS?" + bytes(14), port=6379)) == (
        "10.0.0.2:40000 -> 239.255.0.1:6379",
        40000,
        6379,
    )
    assert flow_ports(b"\x00" * 10) is None
