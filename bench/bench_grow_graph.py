"""Issue 43's figures, online half: a member grown while the graph runs, how long until it serves and what the
control loop feels.

The shipped HalfCheetahVel committee (or --committee's), copied with epsilon 0.25 (--epsilon; its representatives
and members unchanged), in a real-time graph at the members' 20 Hz, the selector with ``grow: auto``. The task
(--target, 3.0 m/s by default) lies outside every ball: the selector asks, the grow worker fine-tunes the nearest
member's copy beside the graph (one torch thread), the gate compares, and if the candidate wins the launcher
starts pacman_policy_K and the next selection of the task goes to it. Printed: the seconds from the request to
the new member's first action (or to the gate's refusal), the longest interval between two observations the sim
published from the request to 10 s after, and the sim's safe-action steps over that span (a tick whose selected
member did not answer in time).

    .venv/bin/python bench/bench_grow_graph.py --steps 5000 --target 0.0 --out bench/results/grow_graph_2026-12-24.json
    .venv/bin/python bench/bench_grow_graph.py --steps 5000 --committee committees/halfcheetah_fwdback --epsilon 0.5 \
        --target -0.6
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from harness.domain import claim_domain_id  # noqa: E402
from harness.graph import Graph, Probe, stamp_seconds, wait_until, write_params  # noqa: E402
from pacman_msgs.msg import GrowRequest  # noqa: E402
from pacman_ros.committee.cover import evaluate_cover  # noqa: E402
from pacman_ros.committee.directory import atomic_write  # noqa: E402
from pacman_ros.committee.manifest import load_manifest, manifest_from_cover, write_manifest  # noqa: E402
from pacman_ros.nodes.qos import GROW_TOPIC, TOPIC_QOS  # noqa: E402


def narrower_copy(shipped_dir: Path, epsilon: float, directory: Path) -> Path:
    """A shipped committee with a smaller epsilon: the same representatives and member files, memberships again."""
    shipped = load_manifest(shipped_dir)
    cover = evaluate_cover(np.stack([t.params for t in shipped.tasks]), shipped.representatives, epsilon, shipped.norm)
    manifest = manifest_from_cover(cover, shipped.family, shipped.tasks, "manual", shipped.seed)
    manifest.control_period_s = shipped.control_period_s
    (directory / "members").mkdir(parents=True)
    for new, old in zip(manifest.members, shipped.members):
        assert old.checkpoint is not None
        for name in (old.checkpoint, old.checkpoint.replace(".safetensors", ".training.safetensors")):
            shutil.copyfile(shipped_dir / name, directory / name)
        new.checkpoint, new.sha256 = old.checkpoint, old.sha256
    write_manifest(directory, manifest)
    return directory


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=5000, help="grow_steps: the new member's fine-tuning")
    p.add_argument("--target", type=float, default=3.0, help="the task outside the cover, m/s (0.0 or 3.0)")
    p.add_argument("--committee", type=Path, default=REPO / "committees" / "halfcheetah_vel", help="shipped committee")
    p.add_argument("--epsilon", type=float, default=0.25, help="the copy's epsilon, smaller than the shipped one")
    p.add_argument("--out", type=Path, help="also write the figures as JSON here")
    args = p.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    domain, _lock = claim_domain_id()  # a domain of this run's own, held while it runs
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    with tempfile.TemporaryDirectory(prefix="bench-grow-") as scratch:
        committee = narrower_copy(args.committee, args.epsilon, Path(scratch) / "committee")
        manifest = load_manifest(committee)
        start = manifest.members[0].tasks[0]  # a covered task, until the bench publishes its own
        realtime = {"mode": "realtime", "rate_hz": 20.0, "family": manifest.family}
        params = write_params(Path(scratch) / "graph.yaml", committee, task_id=start, k=manifest.k, sim=realtime)
        doc = yaml.safe_load(params.read_text())
        doc["pacman_selector"]["ros__parameters"].update(
            {"grow": "auto", "grow_steps": args.steps, "grow_episodes": 5, "grow_margin": 0.0}
        )
        params.write_text(yaml.safe_dump(doc, sort_keys=False))
        probe = Probe()
        requests: list[tuple[float, GrowRequest]] = []
        probe.node.create_subscription(
            GrowRequest, GROW_TOPIC, lambda r: requests.append((time.monotonic(), r)), TOPIC_QOS[GROW_TOPIC]
        )
        graph = Graph(params)
        try:
            graph.wait_line(rf"\[launch\] .*all {manifest.k} managed nodes active", 120)
            wait_until(lambda: probe.actions, 60, "the graph acting")
            sim_before = wait_until(lambda: probe.status("pacman_sim"), 30, "the sim's status")
            mark = len(probe.observations)
            probe.publish_task(parameters=[args.target])
            asked = wait_until(lambda: next((t for t, r in requests if r.id == "grow_1"), None), 60, "the request")
            acted = len(probe.actions)
            timeout = 600 + args.steps  # s: generous for a loaded 2-core machine

            def done() -> bool:
                closed = any(r.state in ("refused", "failed") for _, r in requests)
                return closed or any(a.member == manifest.k for a in probe.actions[acted:])

            wait_until(
                done,
                timeout,
                "member 3 acting, or the request closed",
            )
            final = [r for _, r in requests if r.id == "grow_1"][-1]  # the copy's first request
            serving = time.monotonic()
            time.sleep(10.0)
            statuses = len(probe.statuses)
            sim_after = wait_until(lambda: probe.status("pacman_sim", after=statuses), 30, "the sim's status")
            stamps = [stamp_seconds(o.header.stamp) for o in probe.observations[mark:]]
            gaps = [b - a for a, b in zip(stamps, stamps[1:])]
            figures = {
                "committee": str(args.committee.resolve().relative_to(REPO)),
                "epsilon": args.epsilon,
                "target": args.target,
                "steps": args.steps,
                "state": final.state,
                "member": final.member,
                "candidate_return": final.candidate_return,
                "incumbent_return": final.incumbent_return,
                "seconds_request_to_serving": round(serving - asked, 1),
                "longest_observation_interval_ms": round(1000 * max(gaps), 1) if gaps else None,
                "observations": len(stamps),
                "safe_action_steps_during": int(sim_after["safe_action_steps"]) - int(sim_before["safe_action_steps"]),
                "load_1min": os.getloadavg()[0],
            }
        finally:
            probe.close()
            graph.kill()
    print(json.dumps(figures, indent=1))
    if args.out:
        atomic_write(args.out, (json.dumps(figures, indent=1) + "\n").encode())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
