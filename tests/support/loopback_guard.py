"""Watches every non-loopback interface for DDS (RTPS) packets while the suite runs (and, on request, for
any TCP/UDP traffic on given ports: the Ray test's check).

pacman-ros keeps DDS discovery on loopback by default; this guard turns that promise into a
check: a raw packet socket per interface (Linux AF_PACKET, needs root or CAP_NET_RAW) sees every
frame the machine sends or receives there, and any UDP datagram carrying the RTPS magic is
recorded. It only listens: it never sends anything.
"""

from __future__ import annotations

import select
import socket
import struct
import threading
from dataclasses import dataclass, field
from pathlib import Path

ETH_P_ALL = 0x0003
ETHERTYPE_IPV4, ETHERTYPE_IPV6, ETHERTYPE_VLAN = 0x0800, 0x86DD, 0x8100
IPPROTO_TCP, IPPROTO_UDP = 6, 17
RTPS_MAGIC = b"RTPS"


def _transport(frame: bytes) -> tuple[int, str, str, int] | None:
    """(IP protocol, source address, destination address, offset of the transport header) of an IP frame."""
    if len(frame) < 14:
        return None
    ethertype = struct.unpack_from("!H", frame, 12)[0]
    offset = 14
    if ethertype == ETHERTYPE_VLAN and len(frame) >= 18:
        ethertype = struct.unpack_from("!H", frame, 16)[0]
        offset = 18
    if ethertype == ETHERTYPE_IPV4 and len(frame) >= offset + 20:
        header_len = (frame[offset] & 0x0F) * 4
        source = socket.inet_ntop(socket.AF_INET, frame[offset + 12 : offset + 16])
        address = socket.inet_ntop(socket.AF_INET, frame[offset + 16 : offset + 20])
        return frame[offset + 9], source, address, offset + header_len
    if ethertype == ETHERTYPE_IPV6 and len(frame) >= offset + 40:
        source = socket.inet_ntop(socket.AF_INET6, frame[offset + 8 : offset + 24])
        address = socket.inet_ntop(socket.AF_INET6, frame[offset + 24 : offset + 40])
        return frame[offset + 6], source, address, offset + 40
    return None


def rtps_destination(frame: bytes) -> str | None:
    """Return "address:port" when an Ethernet frame carries an RTPS datagram, else None."""
    found = _transport(frame)
    if found is None or found[0] != IPPROTO_UDP:
        return None
    _, _, address, udp = found
    if len(frame) < udp + 8 + len(RTPS_MAGIC):
        return None
    port = struct.unpack_from("!H", frame, udp + 2)[0]
    if frame[udp + 8 : udp + 8 + len(RTPS_MAGIC)] != RTPS_MAGIC:
        return None
    return f"{address}:{port}"


def flow_ports(frame: bytes) -> tuple[str, int, int] | None:
    """("src -> dst", source port, destination port) of a TCP or UDP frame, else None (for non-DDS checks)."""
    found = _transport(frame)
    if found is None or found[0] not in (IPPROTO_TCP, IPPROTO_UDP) or len(frame) < found[3] + 4:
        return None
    sport, dport = struct.unpack_from("!HH", frame, found[3])
    return f"{found[1]}:{sport} -> {found[2]}:{dport}", sport, dport


IFF_UP = 0x1


def external_interfaces() -> list[str]:
    """Names of the machine's network interfaces that are up, other than loopback."""
    return sorted(
        p.name
        for p in Path("/sys/class/net").iterdir()
        if p.name != "lo" and int((p / "flags").read_text(), 16) & IFF_UP
    )


@dataclass
class LoopbackGuard:
    """Records RTPS datagrams seen on non-loopback interfaces between start() and stop().

    watch_ports: also record every TCP or UDP frame there with one of these ports at either end (in
    ``flows``), for traffic that is not DDS: the Ray test fills it with the ports Ray's processes hold.
    """

    seen: list[str] = field(default_factory=list)
    watch_ports: set[int] | None = None
    flows: list[tuple[str, int, int]] = field(default_factory=list)
    interfaces: list[str] = field(default_factory=list)
    _sockets: list[socket.socket] = field(default_factory=list)
    _stop: threading.Event = field(default_factory=threading.Event)
    _thread: threading.Thread | None = None

    def start(self) -> None:
        """Open one raw socket per external interface; raises PermissionError without CAP_NET_RAW."""
        for name in external_interfaces():
            sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
            sock.bind((name, 0))
            sock.setblocking(False)
            self._sockets.append(sock)
            self.interfaces.append(name)
        self._thread = threading.Thread(target=self._watch, name="loopback-guard", daemon=True)
        self._thread.start()

    def _watch(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select(self._sockets, [], [], 0.2)
            for sock in ready:
                try:
                    frame, (ifname, *_) = sock.recvfrom(65535)
                except BlockingIOError:
                    continue
                except OSError:  # the interface went down: nothing more can cross it
                    self._sockets.remove(sock)
                    continue
                destination = rtps_destination(frame)
                if destination is not None:
                    self.seen.append(f"{ifname} {destination}")
                if self.watch_ports is not None and (flow := flow_ports(frame)) is not None:
                    self.flows.append((f"{ifname} {flow[0]}", flow[1], flow[2]))

    def stop(self) -> list[str]:
        """Stop watching and return what was seen."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        for sock in self._sockets:
            sock.close()
        return self.seen
