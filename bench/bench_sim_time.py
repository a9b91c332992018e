"""What simulated time costs the lock-step graph: its control rate with use_sim_time off and on, same run.

    .venv/bin/python bench/bench_sim_time.py [--seconds 10] [--rounds 2]

Starts the lock-step HalfCheetahVel graph (a random-init three-member committee, 256x256) with pacman-launch,
once per setting and round, alternating, and reads the sim's own steps/s (its status, measured on the steady
clock) over the window. With use_sim_time every node's executor takes one /clock message per env step.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # the graph harness and the tiny committee (harness/, at the root)

from harness.graph import Graph, Probe, wait_until, write_params  # noqa: E402
from harness.tiny_committee import build_committee  # noqa: E402
from pacman_ros.nodes.ros_defaults import apply_ros_defaults  # noqa: E402


def rate(probe: Probe, committee: Path, scratch: Path, sim_time: bool, seconds: float) -> float:
    """Median of the sim's reported steps/s over ``seconds`` of a freshly launched graph."""
    params = write_params(scratch / f"graph-{sim_time}.yaml", committee)
    doc = yaml.safe_load(params.read_text())
    doc["/**"]["ros__parameters"]["use_sim_time"] = sim_time
    params.write_text(yaml.safe_dump(doc))
    seen = len(probe.actions)
    graph = Graph(params)
    try:
        wait_until(lambda: len(probe.actions) > seen + 100, 60, f"the graph acting\n{graph.output()}")
        time.sleep(2.0)  # past the start-up
        mark = len(probe.statuses)
        time.sleep(seconds)
        rates = [
            float({kv.key: kv.value for kv in s.values}["steps_per_s"])
            for s in probe.statuses[mark:]
            if s.name == "pacman_sim"
        ]
        return statistics.median(rates)
    finally:
        graph.kill()
        probe.withdraw_task()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="measuring window per launch")
    parser.add_argument("--rounds", type=int, default=2, help="launches per setting, alternating")
    args = parser.parse_args()
    apply_ros_defaults()
    with tempfile.TemporaryDirectory() as tmp:
        scratch = Path(tmp)
        committee = build_committee(scratch / "committee")
        probe = Probe()
        try:
            results: dict[bool, list[float]] = {False: [], True: []}
            for _ in range(args.rounds):
                for sim_time in (False, True):
                    results[sim_time].append(rate(probe, committee, scratch, sim_time, args.seconds))
                    print(f"use_sim_time {sim_time}: {results[sim_time][-1]:.0f} steps/s", flush=True)
        finally:
            probe.close()
    off, on = statistics.median(results[False]), statistics.median(results[True])
    print(f"lock-step graph: {off:.0f} steps/s wall time, {on:.0f} with use_sim_time (ratio {on / off:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
