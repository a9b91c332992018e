"""Two test hosts on one machine: network namespaces joined by a veth pair, made and removed by the test.

The addresses (10.<a>.<b>.1 and .2 on a /30) exist only inside the two namespaces; nothing routes
between them and the machine's own interfaces, so the graph's DDS traffic crosses the veth pair and
nothing else. Faults go on that pair: iptables' statistic match drops packets (this kernel has no
netem qdisc); a partition drops every packet, or sets the link down.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from harness.graph import wait_until


def missing_tools() -> str:
    """Why two hosts cannot be made here ("" if they can): root, ip and iptables are needed."""
    if os.geteuid() != 0:
        return "needs root (network namespaces)"
    for tool in ("ip", "iptables"):
        if shutil.which(tool) is None:
            return f"needs {tool}: apt-get install {'iproute2' if tool == 'ip' else 'iptables'}"
    return ""


def run(*cmd: str) -> str:
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {out.stderr.strip()}")
    return out.stdout


@dataclass(frozen=True)
class Host:
    """One namespace and the address of its end of the veth pair."""

    netns: str
    address: str
    link: str

    def prefix(self, env: dict[str, str]) -> list[str]:
        """Run a command inside this host with ``env`` set (ip netns exec keeps the rest of the environment)."""
        return ["ip", "netns", "exec", self.netns, "env", *(f"{k}={v}" for k, v in env.items())]

    def drop(self, probability: float) -> None:
        """Drop this share of the packets arriving at this host over the pair (0: stop dropping)."""
        run("ip", "netns", "exec", self.netns, "iptables", "-F", "INPUT")
        if probability > 0:
            rule = ["-A", "INPUT", "-i", self.link, "-m", "statistic", "--mode", "random"]
            run("ip", "netns", "exec", self.netns, "iptables", *rule, "--probability", f"{probability:g}", "-j", "DROP")

    def link_up(self, up: bool) -> None:
        run("ip", "netns", "exec", self.netns, "ip", "link", "set", self.link, "up" if up else "down")


@contextmanager
def two_hosts(tag: str) -> Iterator[tuple[Host, Host]]:
    """("robot", "compute") hosts for this test run; removed on exit, whatever happened."""
    pid = os.getpid()
    a, b = 100 + pid % 100, (pid // 100) % 250
    names = (f"pacman_{tag}_robot_{pid}", f"pacman_{tag}_compute_{pid}")
    links = (f"pr{pid % 100000}", f"pc{pid % 100000}")
    hosts = tuple(Host(n, f"10.{a}.{b}.{i + 1}", link) for i, (n, link) in enumerate(zip(names, links)))
    try:
        for host in hosts:
            run("ip", "netns", "add", host.netns)
            run("ip", "netns", "exec", host.netns, "ip", "link", "set", "lo", "up")
        run(
            "ip",
            "link",
            "add",
            links[0],
            "netns",
            names[0],
            "type",
            "veth",
            "peer",
            "name",
            links[1],
            "netns",
            names[1],
        )
        for host in hosts:
            run("ip", "netns", "exec", host.netns, "ip", "addr", "add", f"{host.address}/30", "dev", host.link)
            run("ip", "netns", "exec", host.netns, "ip", "link", "set", host.link, "up")
        # A veth end is operationally up (carrier) a moment after both are set up. Fast DDS sends from the
        # interfaces up when a participant starts: one that started before had no sender on the veth and was
        # never discovered by the other host (seen once in several runs: its member never got the selection).
        wait_until(
            lambda: all(
                " state UP " in run("ip", "netns", "exec", h.netns, "ip", "-o", "link", "show", "dev", h.link)
                for h in hosts
            ),
            10,
            "both ends of the veth pair up",
        )
        yield hosts[0], hosts[1]
    finally:
        for host in hosts:
            for pid_text in run_quiet("ip", "netns", "pids", host.netns).split():
                try:
                    os.kill(int(pid_text), 9)
                except ProcessLookupError:
                    pass
            run_quiet("ip", "netns", "del", host.netns)  # takes its end of the veth pair with it


def run_quiet(*cmd: str) -> str:
    """Clean-up: run, and never raise."""
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
    return out.stdout if out.returncode == 0 else ""
