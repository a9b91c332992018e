"""Benchmark: the graph split over two hosts under network faults (loss, partition, delay where netem exists).

The sim and the selector run on one network namespace ("robot"), the three policies on another
("compute"); the two are joined by a veth pair. Faults go on that pair: iptables drops a share of
the packets in each direction, all of them (a partition), or the link goes down. For each case the bench measures the
real-time graph at 50 Hz: the share of ticks served by a fresh action, the ticks the watchdog
filled with the safe action, the time from the fault's end to the first fresh action, and whether
any node restarted or the selection changed. It then measures the lock-step rate under each
case. The no-fault case, measured in the same run, is the reference. Needs root, ip and iptables.

    .venv/bin/python bench/bench_network.py                 # about 2 minutes
    .venv/bin/python bench/bench_network.py --seconds 20    # longer windows
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from dataclasses import asdict
from pathlib import Path

# harness/ at the root: the two test hosts, the fault cases and the probe run inside a host
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from harness.domain import claim_domain_id  # noqa: E402
from harness.graph import write_params  # noqa: E402
from harness.hosts import missing_tools  # noqa: E402
from harness.network_faults import FaultCase, FaultResult, netem_available, run_case, split_graph  # noqa: E402
from harness.tiny_committee import build_committee  # noqa: E402
from pacman_ros.nodes.ros_defaults import apply_ros_defaults  # noqa: E402

REALTIME = {"mode": "realtime", "rate_hz": 50.0, "watchdog_timeout": 0.1, "allow_rate_mismatch": True}


def serve(graphs: list) -> None:
    graphs[1].wait_line(r"selected \(sequence", 60)  # member 1 acts


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=8.0, help="length of each loss and delay window")
    parser.add_argument("--out", type=Path, default=Path("out/bench_network.json"), help="results as JSON")
    args = parser.parse_args()
    if missing_tools():
        print(f"bench_network: {missing_tools()}", file=sys.stderr)
        return 2
    apply_ros_defaults()
    domain, _lock = claim_domain_id()
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    s = args.seconds
    cases = [
        FaultCase("no fault (reference)", s),
        FaultCase("5 % loss", s, loss=0.05),
        FaultCase("20 % loss", s, loss=0.20),
        FaultCase("2 s partition", 2.0, partition="drop"),
        FaultCase("2 s link down", 2.0, partition="link"),
    ]
    with tempfile.TemporaryDirectory() as tmp:
        committee = build_committee(Path(tmp) / "committee")
        results: dict[str, list[FaultResult]] = {"realtime": [], "lockstep": []}
        with split_graph(write_params(Path(tmp) / "rt.yaml", committee, task_id="vel_1.500", sim=REALTIME)) as (
            robot,
            compute,
            graphs,
        ):
            serve(graphs)
            netem = netem_available(robot)
            if not netem:
                cases += [
                    FaultCase("delay 5 ms +- 2 ms", s, delay="5ms 2ms"),
                    FaultCase("delay 20 ms", s, delay="20ms"),
                ]
            for case in cases:
                results["realtime"].append(run_case(case, robot, compute, graphs))
                print(f"realtime  {results['realtime'][-1]}", file=sys.stderr)
        with split_graph(write_params(Path(tmp) / "ls.yaml", committee, task_id="vel_1.500")) as (
            robot,
            compute,
            graphs,
        ):
            serve(graphs)
            for case in cases:  # the same faults
                results["lockstep"].append(run_case(case, robot, compute, graphs))
                print(f"lockstep  {results['lockstep'][-1]}", file=sys.stderr)
    print(f"real-time graph at 50 Hz over two hosts (veth pair, static peers, UDP); netem: {netem or 'available'}")
    print(f"{'case':<22} {'ticks':>5} {'fresh':>6} {'safe':>5} {'heal->fresh':>11} {'restarts':>8} {'selection':>9}")
    for r in results["realtime"]:
        heal = "-" if r.heal_to_fresh_s is None else f"{r.heal_to_fresh_s * 1000:.0f} ms"
        kept = "kept" if r.selection_kept else "LOST"
        print(
            f"{r.case.name:<22} {r.ticks:>5} {r.fresh_share:>6.1%} {r.safe_ticks:>5} {heal:>11} {r.restarts:>8} "
            f"{kept:>9}"
        )
    reference = results["lockstep"][0].steps_per_s
    print("\nlock-step graph over two hosts")
    print(f"{'case':<22} {'steps/s':>8} {'vs no fault':>11}")
    for r in results["lockstep"]:
        print(f"{r.case.name:<22} {r.steps_per_s:>8.0f} {r.steps_per_s / reference:>10.2f}x")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(
        json.dumps({k: [asdict(r) for r in v] for k, v in results.items()} | {"netem": netem}, indent=1)
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
