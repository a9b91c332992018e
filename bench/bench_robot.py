"""How well the robot graph tracks covered targets on the stand-in robot, beside the real-time sim graph.

    .venv/bin/python bench/bench_robot.py [--targets 0.5 1.5 2.5] [--settle 4] [--seconds 10]

Runs, one after the other, the shipped HalfCheetahVel committee in the real-time sim graph
(params/halfcheetah_vel_realtime.yaml, 20 Hz) and in the robot graph (params/halfcheetah_vel_robot.yaml, the
robot bridge at 20 Hz against harness/standin_robot.py, enabled through ~/enable). For each target (one
per member's ball by default) it publishes the task, waits ``--settle`` seconds, then averages over
``--seconds`` the forward velocity (observation[8], qvel[0]) of every /sim/observation: its mean, and the
mean of |velocity - target| (the reward's velocity term without its sign). The sim graph runs 200-step
episodes (a reset every 10 s); the robot never resets.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # harness/ at the root

from harness.domain import claim_domain_id  # noqa: E402
from harness.graph import Graph, Probe, wait_until  # noqa: E402

COMMITTEE = REPO / "committees" / "halfcheetah_vel"
FORWARD = 8  # observation index of qvel[0], the forward velocity


def params(name: str, scratch: Path) -> Path:
    """A shipped params file with the committee as an absolute path."""
    doc = yaml.safe_load((REPO / "params" / name).read_text())
    doc["/**"]["ros__parameters"]["committee"] = str(COMMITTEE)
    path = scratch / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def track(probe: Probe, targets: list[float], settle: float, seconds: float) -> list[tuple[float, float, float, int]]:
    """(target, mean velocity, mean |velocity - target|, observations) per target."""
    rows = []
    for target in targets:
        probe.publish_task(parameters=[target])
        time.sleep(settle)
        mark = len(probe.observations)
        time.sleep(seconds)
        v = [o.observation[FORWARD] for o in probe.observations[mark:] if not (o.terminated or o.truncated)]
        rows.append((target, sum(v) / len(v), sum(abs(x - target) for x in v) / len(v), len(v)))
        print(f"  target {target:.2f}: mean velocity {rows[-1][1]:.3f}, mean |error| {rows[-1][2]:.3f} ({len(v)} obs)")
    return rows


def run(graph_file: Path, probe: Probe, args: argparse.Namespace, robot: bool) -> list[tuple[float, float, float, int]]:
    graph = Graph(graph_file)
    try:
        graph.wait_line(r"\[launch\] .* active; all \d+ policy nodes active", 90)
        wait_until(lambda: len(probe.observations) > 20, 30, "observations")
        if robot:
            done = probe.enable_bridge()
            assert done.success, done.message
        return track(probe, args.targets, args.settle, args.seconds)
    finally:
        graph.stop()
        probe.withdraw_task()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--targets", type=float, nargs="+", default=[0.5, 1.5, 2.5])
    parser.add_argument("--settle", type=float, default=4.0, help="seconds after each switch before measuring")
    parser.add_argument("--seconds", type=float, default=10.0, help="seconds measured per target")
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    domain, _lock = claim_domain_id()
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    probe = Probe()
    results = {}
    with tempfile.TemporaryDirectory() as scratch:
        print("real-time sim graph (params/halfcheetah_vel_realtime.yaml):")
        results["sim"] = run(params("halfcheetah_vel_realtime.yaml", Path(scratch)), probe, args, robot=False)
        standin = subprocess.Popen([sys.executable, "-m", "harness.standin_robot"], cwd=REPO)
        try:
            print("robot graph on the stand-in robot (params/halfcheetah_vel_robot.yaml):")
            results["robot"] = run(params("halfcheetah_vel_robot.yaml", Path(scratch)), probe, args, robot=True)
        finally:
            standin.terminate()
            standin.wait(timeout=10)
    probe.close()
    print(
        "\n| target (m/s) | sim: mean velocity | sim: mean abs error | robot: mean velocity | robot: mean abs error |"
    )
    print("| --- | --- | --- | --- | --- |")
    for sim, rob in zip(results["sim"], results["robot"], strict=True):
        print(f"| {sim[0]:.2f} | {sim[1]:.3f} | {sim[2]:.3f} | {rob[1]:.3f} | {rob[2]:.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
