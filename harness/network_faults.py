"""Network faults on a graph split over two test hosts, and what the graph did under them.

Shared by tests/graph/test_graph_network_faults.py (the partition case, asserted) and
bench/bench_network.py (every case, measured). The graph runs with the sim and the selector on
"robot" and the policies on "compute" (harness/hosts.py); a probe on the robot host
(harness/net_probe.py) records what the sim sees while the fault is on.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from harness.graph import REPO, Graph
from harness.hosts import Host, run, two_hosts

ROBOT_NODES, COMPUTE_NODES = "pacman_sim,pacman_selector", "pacman_policy_0,pacman_policy_1,pacman_policy_2"
WARMUP_S = 6.0  # probe time before the fault: the graph is serving and the probe has matched every topic
AFTER_S = 4.0  # probe time after the fault


@dataclass(frozen=True)
class FaultCase:
    """One fault on the veth pair, on for ``seconds``."""

    name: str
    seconds: float
    loss: float = 0.0  # share of packets dropped in each direction
    partition: str = ""  # "drop": every packet over the pair dropped, the link up; "link": the link set down
    delay: str = ""  # netem delay ("5ms 2ms"), where the kernel has netem


@dataclass(frozen=True)
class FaultResult:
    """What the graph did while one fault was on (and right after it)."""

    case: FaultCase
    ticks: int  # sim steps between its first and last status report inside the fault
    fresh_share: float  # of those, the share that applied an action received since the tick before
    safe_ticks: int  # ticks the watchdog filled with the safe action
    heal_to_fresh_s: float | None  # after the fault: until the first action answering a post-fault observation
    restarts: int  # node restarts the launchers reported
    selection_kept: bool  # the sim followed one selection, the one from before the fault, throughout
    steps_per_s: float  # sim steps per second while the fault was on


def host_env(host: Host, peer: Host) -> dict[str, str]:
    """Static peers over UDP only (two processes on one machine would otherwise use shared memory)."""
    return {
        "ROS_DOMAIN_ID": os.environ["ROS_DOMAIN_ID"],
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
        "ROS_STATIC_PEERS": peer.address,
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
    }


@contextmanager
def split_graph(params: Path) -> Iterator[tuple[Host, Host, list[Graph]]]:
    """The graph of ``params`` over two fresh hosts: (robot, compute, the two launchers)."""
    with two_hosts("f") as (robot, compute):
        graphs = [
            Graph(params, "--only", ROBOT_NODES, wrap=robot.prefix(host_env(robot, compute))),
            Graph(params, "--only", COMPUTE_NODES, wrap=compute.prefix(host_env(compute, robot))),
        ]
        try:
            yield robot, compute, graphs
        finally:
            for graph in graphs:
                graph.kill()


def netem_available(host: Host) -> str:
    """ "" if the kernel has the netem qdisc, else why not (this machine's kernel has none)."""
    out = subprocess.run(
        ["ip", "netns", "exec", host.netns, "tc", "qdisc", "add", "dev", host.link, "root", "netem", "delay", "1ms"],
        capture_output=True,
        text=True,
    )
    if out.returncode != 0:
        return out.stderr.strip() or "tc netem failed"
    run("ip", "netns", "exec", host.netns, "tc", "qdisc", "del", "dev", host.link, "root")
    return ""


def apply(case: FaultCase, hosts: tuple[Host, Host], on: bool) -> None:
    for host in hosts:
        if case.loss:
            host.drop(case.loss if on else 0.0)
        if case.partition == "drop":
            host.drop(1.0 if on else 0.0)
        elif case.partition == "link":
            host.link_up(not on)
        if case.delay:
            verb = (
                ["add", "dev", host.link, "root", "netem", "delay", *case.delay.split()]
                if on
                else ["del", "dev", host.link, "root"]
            )
            run("ip", "netns", "exec", host.netns, "tc", "qdisc", *verb)


def run_case(case: FaultCase, robot: Host, compute: Host, graphs: list[Graph]) -> FaultResult:
    """Probe the robot host, turn the fault on after WARMUP_S for ``case.seconds``, and measure."""
    env = host_env(robot, compute)
    restarts_before = sum("restarting" in line for g in graphs for line in g.lines)
    probe = subprocess.Popen(
        [*robot.prefix(env), sys.executable, "-m", "harness.net_probe", str(WARMUP_S + case.seconds + AFTER_S)],
        cwd=REPO,
        stdout=subprocess.PIPE,
        text=True,
    )
    time.sleep(WARMUP_S)
    start = time.time()
    apply(case, (robot, compute), on=True)
    try:
        time.sleep(case.seconds)
    finally:
        apply(case, (robot, compute), on=False)
    healed = time.time()
    out, _ = probe.communicate(timeout=WARMUP_S + case.seconds + AFTER_S + 60)
    record = json.loads(out.splitlines()[-1])
    restarts = sum("restarting" in line for g in graphs for line in g.lines) - restarts_before
    return measure(case, record, start, healed, restarts)


def measure(case: FaultCase, record: dict, start: float, healed: float, restarts: int) -> FaultResult:
    sims = record["sim"]
    # the sim's counters come in its 1 s status reports: compare the first and the last report inside the fault,
    # so the window holds no tick from before or after it (a 2 s partition spans one or two reports)
    before = min((s for s in sims if s[0] >= start), key=lambda s: s[0])
    during = max((s for s in sims if s[0] <= healed), key=lambda s: s[0])
    ticks = int(during[1]["steps"]) - int(before[1]["steps"])
    fresh = int(during[1].get("fresh_action_ticks", 0)) - int(before[1].get("fresh_action_ticks", 0))
    safe = int(during[1]["safe_action_steps"]) - int(before[1]["safe_action_steps"])
    first_obs = next((o for o in record["observations"] if o[0] > healed), None)
    heal_to_fresh = None
    if first_obs is not None:
        answer = next(
            (a for a in record["actions"] if a[0] > healed and (a[2], a[3]) >= (first_obs[1], first_obs[2])), None
        )
        heal_to_fresh = None if answer is None else answer[0] - healed
    members = {s[1]["selected_member"] for s in sims}
    sequences = {s[1] for s in record["selections"]}
    return FaultResult(
        case,
        ticks,
        fresh / ticks if ticks else 0.0,
        safe,
        heal_to_fresh,
        restarts,
        len(members) == 1 and len(sequences) <= 1,
        ticks / max(during[0] - before[0], 1e-9),
    )
