"""The local Ray that pacman-experiment starts sends nothing off the machine: a raw-socket guard on every
non-loopback interface sees no TCP or UDP frame on any port Ray's processes hold (nor any DDS packet)
while Ray starts, runs tasks and shuts down."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.support.loopback_guard import LoopbackGuard

REPO = Path(__file__).resolve().parents[2]

# In a fresh interpreter: pacman-experiment's local Ray, a few tasks, then every port its process tree holds.
SCRIPT = r"""
import json, os, re
from pathlib import Path
from pacman_ros.experiments.runner import start_ray
from tests.support.processes import descendants

start_ray(num_cpus=2)  # before anything imports ray, as pacman-experiment does
import ray

assert sum(ray.get([ray.remote(lambda x: x * x).remote(i) for i in range(8)])) == 140
nodes = sorted({n["NodeManagerAddress"] for n in ray.nodes()})

inodes = set()
for pid in descendants(os.getpid()) | {os.getpid()}:
    try:
        for fd in Path(f"/proc/{pid}/fd").iterdir():
            m = re.fullmatch(r"socket:\[(\d+)\]", os.readlink(fd))
            if m:
                inodes.add(m.group(1))
    except OSError:
        continue
ports, listening = set(), set()
for table in ("tcp", "tcp6", "udp", "udp6"):
    for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
        cols = line.split()
        if cols[9] in inodes:
            ports |= {int(cols[1].rsplit(":", 1)[1], 16), int(cols[2].rsplit(":", 1)[1], 16)}
            if table.startswith("tcp") and cols[3] == "0A":  # LISTEN: the address it is bound to
                listening.add(cols[1].rsplit(":", 1)[0])
ray.shutdown()
print(json.dumps({"ports": sorted(ports - {0}), "nodes": nodes, "listening": sorted(listening)}))
"""


def test_local_ray_sends_no_packet_off_the_machine() -> None:
    guard = LoopbackGuard(watch_ports=set())
    try:
        guard.start()
    except PermissionError:
        pytest.skip("the packet guard needs root or CAP_NET_RAW")
    env = os.environ | {"PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=300)
    time.sleep(0.5)  # frames still in flight reach the guard
    guard.stop()
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.splitlines()[-1])
    assert report["nodes"] == ["127.0.0.1"], f"Ray registered its node at {report['nodes']}, not loopback"
    loopback = {"0100007F", "0000000000000000FFFF00000100007F", "00000000000000000000000001000000"}  # /proc/net hex
    assert set(report["listening"]) <= loopback, f"Ray listens beyond loopback: {report['listening']}"
    ports = set(report["ports"])
    assert len(ports) > 3, "Ray's processes hold sockets: the check sees them"
    leaked = [flow for flow, sport, dport in guard.flows if sport in ports or dport in ports]
    assert not leaked, f"Ray traffic left loopback: {leaked[:10]}"
    assert not guard.seen
