"""Soak of the deployment graph: 100,000 lock-step steps with the task switched at every episode.

    .venv/bin/python bench/bench_soak.py [--committee committees/halfcheetah_vel] [--steps 100000]

Starts the lock-step HalfCheetahVel graph with pacman-launch (sim, selector, one policy process per
member) and, whenever an episode ends, publishes the next task of a cycle that visits every member.
Reported at the start (after a warm-up) and at the end, and as the end/start ratio:
  - the control rate (from the sim's step counter on /diagnostics);
  - the control-step latency p50/p99 (observation n -> observation n+1, message stamps) and the hop
    observation -> action (one DDS hop plus inference), recorded over a short window only, so that the
    recorder does not slow the rest of the run;
  - the resident memory (RSS) of every node process.
The task switches run during the measurement windows too. Also checked: no node restarted, the sim
reported no fault, and every switch was served (its selection came back) before the next episode ended.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # the graph harness (harness/, at the root)

from harness.graph import GRAPH_NODES, RECORD, Graph, Probe, rss_mb, wait_until, write_params  # noqa: E402
from pacman_msgs.msg import Action, Observation  # noqa: E402
from pacman_ros.nodes.qos import ACTION_TOPIC, OBSERVATION_TOPIC  # noqa: E402
from pacman_ros.nodes.ros_defaults import apply_ros_defaults  # noqa: E402
from pacman_ros.nodes.wire import stamp_seconds  # noqa: E402

TARGETS = (0.2, 1.1, 2.7, 0.9, 1.9, 2.4, 0.5, 1.5, 3.0)  # HalfCheetahVel targets, in turn across the members


def latencies(probe: Probe, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """Control-step intervals and observation -> action hops (seconds) over a window of ``seconds``."""
    observations: list[Observation] = []
    actions: list[Action] = []
    subs = [
        probe.node.create_subscription(Observation, OBSERVATION_TOPIC, observations.append, RECORD),
        probe.node.create_subscription(Action, ACTION_TOPIC, actions.append, RECORD),
    ]
    time.sleep(seconds)
    for sub in subs:
        probe.node.destroy_subscription(sub)
    stamps = {(o.episode, o.step): stamp_seconds(o.header.stamp) for o in observations}
    steps = [stamps[(e, s + 1)] - t for (e, s), t in stamps.items() if (e, s + 1) in stamps]
    hops = [
        stamp_seconds(a.header.stamp) - stamps[(a.episode, a.step)] for a in actions if (a.episode, a.step) in stamps
    ]
    return np.array(steps), np.array(hops)


def measure(probe: Probe, pids: dict[str, int], seconds: float) -> dict[str, object]:
    steps, hops = latencies(probe, seconds)
    return {
        "rate": probe.sim_rate(seconds),
        "step_p50": np.percentile(steps, 50) * 1e3,
        "step_p99": np.percentile(steps, 99) * 1e3,
        "hop_p50": np.percentile(hops, 50) * 1e3,
        "hop_p99": np.percentile(hops, 99) * 1e3,
        "rss": {n: rss_mb(pids[n]) for n in GRAPH_NODES},
    }


class Switcher:
    """Publishes the next task of TARGETS whenever an episode ends, in a thread, for the whole run."""

    def __init__(self, probe: Probe) -> None:
        self.probe = probe
        self.switches = 0
        self.unserved = 0  # switches whose selection had not come back by the next episode's end
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        probe, seen, pending = self.probe, len(self.probe.episodes), None
        while not self._stop.wait(0.005):
            if len(probe.episodes) == seen:
                continue
            seen = len(probe.episodes)
            if pending and not any(s.task_id == pending[0] for s in probe.selections[pending[1] :]):
                self.unserved += 1
            target = TARGETS[self.switches % len(TARGETS)]
            pending = (f"vel_{target:.3f}", len(probe.selections))
            probe.publish_task(parameters=[target])
            self.switches += 1

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)


def counters(probe: Probe) -> dict[str, int]:
    status = probe.status("pacman_sim") or {}
    return {key: int(status.get(key, 0)) for key in ("steps", "episodes", "faults", "timeouts", "ignored_actions")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--committee",
        type=Path,
        default=REPO / "committees" / "halfcheetah_vel",
        help="a three-member HalfCheetahVel committee directory (default: the shipped one)",
    )
    parser.add_argument("--steps", type=int, default=100_000, help="lock-step steps to run")
    parser.add_argument("--window", type=float, default=3.0, help="seconds of each start/end measurement")
    args = parser.parse_args(argv)
    if args.steps < 10_000 or args.window <= 0:
        parser.error("--steps must be >= 10000 and --window > 0")
    apply_ros_defaults()
    work = Path(tempfile.mkdtemp(prefix="bench_soak_"))
    params = write_params(work / "graph.yaml", args.committee.resolve(), task_id="vel_1.500")
    probe = Probe(control=False)
    graph = Graph(params)
    switcher: Switcher | None = None
    try:
        probe.wait_all_reporting(120, what=f"\n{graph.output()[-2000:]}")
        wait_until(lambda: counters(probe)["steps"] > 2000, 120, f"the warm-up\n{graph.output()[-2000:]}")
        pids = graph.pids()
        switcher = Switcher(probe)
        start = measure(probe, pids, args.window)
        first, first_result = counters(probe), len(probe.episodes)
        began = time.monotonic()
        with tqdm(total=args.steps, unit="step", desc="soak", file=sys.stderr) as bar:
            while (done := counters(probe)["steps"] - first["steps"]) < args.steps:
                bar.update(done - bar.n)
                if time.monotonic() - began > 3600:
                    raise SystemExit("the soak did not finish within an hour")
                time.sleep(0.1)
            bar.update(args.steps - bar.n)
        elapsed = time.monotonic() - began
        last = counters(probe)
        lengths = np.array([r.length for r in probe.episodes[first_result:]])
        end = measure(probe, pids, args.window)
        switcher.stop()
        restarted = graph.pids() != pids or "restarting" in graph.output()
    finally:
        if switcher is not None:
            switcher.stop()
        graph.kill()
        probe.close()

    delta = {key: last[key] - first[key] for key in last}
    steps = delta["steps"]
    print(
        f"\nsoak: {steps:,} lock-step steps in {elapsed:.0f} s ({steps / elapsed:,.0f} steps/s), "
        f"{delta['episodes']} episodes, {switcher.switches} task switches in all ({switcher.unserved} not served "
        f"within an episode); during the soak: faults {delta['faults']}, action timeouts {delta['timeouts']}, "
        f"ignored actions {delta['ignored_actions']}; restarts {'yes' if restarted else 'none'}; episode length "
        f"min {lengths.min()}, median {np.median(lengths):g}, max {lengths.max()}"
    )
    print(f"{'':28s} {'start':>10s} {'end':>10s} {'end/start':>10s}")
    for key, label in (
        ("rate", "control rate (steps/s)"),
        ("step_p50", "control step p50 (ms)"),
        ("step_p99", "control step p99 (ms)"),
        ("hop_p50", "obs -> action p50 (ms)"),
        ("hop_p99", "obs -> action p99 (ms)"),
    ):
        a, b = float(start[key]), float(end[key])  # type: ignore[arg-type]
        print(f"{label:28s} {a:10.3f} {b:10.3f} {b / a:10.2f}")
    for name in GRAPH_NODES:
        a, b = start["rss"][name], end["rss"][name]  # type: ignore[index]
        print(f"{'RSS ' + name + ' (MB)':28s} {a:10.1f} {b:10.1f} {b / a:10.2f}")
    return 1 if restarted or delta["faults"] or switcher.unserved else 0


if __name__ == "__main__":
    raise SystemExit(main())
