"""What a task switch costs on the robot graph with the policies' ``observe_standing_by`` true and false.

    .venv/bin/python bench/bench_robot_switch.py [--switches 12] [--rounds 2] [--rate 50] [--k 3]

For each setting, in alternating order round by round (a VM's speed drifts over minutes), it starts the stand-in
robot and the robot graph of bench/bench_robot_cost.py (random-init members of the shipped shape, the bridge
ticking on joint_states at --rate), enables the bridge, then switches the task --switches times between the first
and the last member's balls, a second apart, and prints the time from each descriptor's stamp to the new
member's first action's stamp (p50 and max) and the bridge's watchdog warnings over the switches (a stale action
input holds or stops the command). With ``false`` a standing-by process has no observation reader, so the new
member's first action waits for its reader to match. Nothing here is a pass or fail; docs/benchmarks.md keeps the
figures, dated, with this command.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # harness/ at the root

from bench_robot_cost import committee, enabled_graph, params  # noqa: E402

from harness.domain import claim_domain_id  # noqa: E402
from harness.graph import Graph, Probe, wait_until  # noqa: E402
from pacman_ros.nodes.wire import stamp_seconds  # noqa: E402

WATCHDOG = r"\[pacman_robot_bridge\] .*input \S+: (?!back)"  # pacman_ros/robot/watchdog.py: an input went bad


def switches(probe: Probe, graph: Graph, k: int, count: int, centres: list[float]) -> tuple[list[float], list[str]]:
    """``count`` switches between member 0 and member k-1; ms from each descriptor to the new member's first action,
    and the bridge's watchdog lines meanwhile."""
    lines = len(graph.lines)
    waits = []
    for i in range(count):
        member = k - 1 if i % 2 == 0 else 0
        mark = len(probe.actions)
        sent = probe.publish_task(parameters=[centres[member]])
        first = wait_until(
            lambda: next((a for a in probe.actions[mark:] if a.member == member), None), 20, f"member {member} acting"
        )
        waits.append(1e3 * (stamp_seconds(first.header.stamp) - sent))
        time.sleep(1.0)
    return waits, [line for line in graph.lines[lines:] if re.search(WATCHDOG, line)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--switches", type=int, default=12, help="task switches per run")
    parser.add_argument("--rounds", type=int, default=2, help="runs of each setting, the order alternating")
    parser.add_argument("--rate", type=float, default=50.0, help="control rate (Hz) of the bridge and the robot")
    parser.add_argument("--k", type=int, default=3, help="committee size")
    args = parser.parse_args()
    if args.switches < 1 or args.rounds < 1 or args.k < 2:
        parser.error("--switches and --rounds must be >= 1, --k >= 2")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    domain, _lock = claim_domain_id()
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    width = 3.0 / args.k
    centres = [width * (i + 0.5) for i in range(args.k)]  # bench_robot_cost.committee's members
    probe = Probe()  # records the actions
    try:
        with tempfile.TemporaryDirectory() as tmp:
            scratch = Path(tmp)
            directory = committee(scratch, args.k)
            for round_ in range(args.rounds):
                for observe in (True, False) if round_ % 2 == 0 else (False, True):
                    graph_file = params(scratch, directory, args.k, "numpy", args.rate, observe)
                    with enabled_graph(probe, graph_file, args.k, args.rate, centres[0]) as (graph, _):
                        time.sleep(3.0)
                        waits, warnings = switches(probe, graph, args.k, args.switches, centres)
                    print(
                        f"round {round_ + 1}, observe_standing_by {str(observe).lower()}: descriptor -> new member's "
                        f"first action p50 {np.median(waits):.1f} ms, max {max(waits):.1f} ms over {len(waits)} "
                        f"switches; watchdog warnings {len(warnings)}",
                        flush=True,
                    )
                    for line in warnings[:3]:
                        print(f"  {line}")
    finally:
        probe.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
