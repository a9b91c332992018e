"""Benchmark of the deployment graph against the same env and policy in one process without ROS.

    .venv/bin/python bench/bench_graph.py [--committee DIR] [--seconds 10]

Starts the lock-step HalfCheetahVel graph with pacman-launch (sim, selector, one policy process per
member) and measures, in this order:
  1. the references: make_env + load_policy in this process, no ROS (steps/s, act and step times),
     and a bare rclpy round trip to another process (harness/echo_node.py);
  2. the lock-step control rate through the graph (from the sim's step counter on /diagnostics, with
     nothing else subscribed to the control stream), and its ratio to the reference;
  3. per-hop latency p50/p99 from message stamps: sim publishes observation -> policy publishes its
     action (one DDS hop plus inference), action -> next observation (one hop plus an env step);
  4. task-switch latency: descriptor published -> first action of the new member;
  5. checkpoint-swap latency: parameter set sent -> accepted, and -> first action of the new weights,
     with the longest control-step interval around the swap.
Without --committee it builds a three-member committee of random-init members (256x256, the real
architecture: inference costs the same as a trained member's).

    .venv/bin/python bench/bench_graph.py --realtime [--rate-hz 50] [--seconds 10]

measures instead the real-time graph: the sim's step rate against its clock, and the share of ticks the
watchdog filled with the safe action (figures the real-time graph tests no longer assert).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # the graph harness and the tiny committee (harness/, at the root)

from harness.graph import Graph, Probe, wait_until, write_params  # noqa: E402
from harness.tiny_committee import build_committee, member_checkpoint  # noqa: E402
from pacman_msgs.msg import Observation  # noqa: E402
from pacman_ros.committee.directory import MEMBERS_DIR, checkpoint_path  # noqa: E402
from pacman_ros.committee.manifest import load_manifest  # noqa: E402
from pacman_ros.nodes.ros_defaults import apply_ros_defaults  # noqa: E402
from pacman_ros.nodes.wire import stamp_seconds, to_wire  # noqa: E402
from pacman_ros.policy.inference import load_policy  # noqa: E402
from pacman_ros.sim.env import make_env  # noqa: E402


def percentiles(values: list[float]) -> str:
    if not values:
        return "n/a"
    ms = np.array(values) * 1e3
    return f"p50 {np.percentile(ms, 50):7.3f} ms   p99 {np.percentile(ms, 99):7.3f} ms   (n={len(ms)})"


def reference(committee: Path, seconds: float) -> dict[str, float]:
    """Steps/s of act + clip + step in one process, the graph's work without the graph."""
    manifest = load_manifest(committee)
    env = make_env(manifest.family)
    task = env.family.resolve(params=[1.5])
    env.set_task(task)
    policy = load_policy(checkpoint_path(committee, manifest.members[1]))
    low, high = env.action_space.low.astype(np.float64), env.action_space.high.astype(np.float64)
    obs, _ = env.reset(seed=0)
    steps, act_s, step_s = 0, 0.0, 0.0
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        t0 = time.perf_counter()
        action = policy.act(obs, task.params)
        t1 = time.perf_counter()
        obs, _, terminated, truncated, _ = env.step(np.clip(action, low, high))
        step_s += time.perf_counter() - t1
        act_s += t1 - t0
        steps += 1
        if terminated or truncated:
            obs, _ = env.reset()
    return {"rate": steps / seconds, "act_us": act_s / steps * 1e6, "step_us": step_s / steps * 1e6}


def first_action_of(probe: Probe, policy, theta: np.ndarray, mark_obs: int, mark_act: int):
    """The first recorded action (from index ``mark_act``) that ``policy`` computed, or None yet."""
    states = {(o.episode, o.step): o for o in probe.observations[mark_obs:] if not (o.terminated or o.truncated)}
    for action in probe.actions[mark_act:]:
        state = states.get((action.episode, action.step))
        if state is not None and np.allclose(
            np.array(action.action), policy.act(np.array(state.observation), theta), rtol=0, atol=1e-12
        ):
            return action
    return None


def bare_round_trips(seconds: float) -> list[float]:
    """Round trips of one Observation to harness/echo_node.py (another process) and back, both sides
    on a plain SingleThreadedExecutor: what rclpy itself costs on this machine right now."""
    echo = subprocess.Popen([sys.executable, str(REPO / "harness" / "echo_node.py")], stdout=subprocess.PIPE, text=True)
    context = Context()
    rclpy.init(context=context)
    try:
        assert echo.stdout is not None and echo.stdout.readline().strip() == "ready"
        node = Node("bench_round_trip", context=context)
        publisher = node.create_publisher(Observation, "/pacman_test/Observation/in", 10)
        echoed: list[Observation] = []
        node.create_subscription(Observation, "/pacman_test/Observation/out", echoed.append, 10)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + 30
        while not (publisher.get_subscription_count() and node.count_publishers("/pacman_test/Observation/out")):
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() > deadline:
                raise SystemExit("the echo node did not match within 30 s")
        msg = Observation(observation=to_wire(np.zeros(17)))
        times: list[float] = []
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            count, t0 = len(echoed), time.perf_counter()
            publisher.publish(msg)
            while len(echoed) == count:
                executor.spin_once(timeout_sec=1.0)
            times.append(time.perf_counter() - t0)
        executor.shutdown()
        node.destroy_node()
        return times[10:]
    finally:
        echo.terminate()
        echo.wait(timeout=10)
        rclpy.try_shutdown(context=context)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--committee", type=Path, help="committee directory (default: a random-init one)")
    parser.add_argument("--seconds", type=float, default=10.0, help="measuring window of the rate phases")
    parser.add_argument("--switches", type=int, default=20, help="task switches to time")
    parser.add_argument("--swaps", type=int, default=10, help="checkpoint swaps to time")
    parser.add_argument("--joint-states-every", type=int, default=1, help="sim parameter joint_states_every")
    parser.add_argument("--realtime", action="store_true", help="measure the real-time graph's rate instead")
    parser.add_argument("--rate-hz", type=float, default=50.0, help="--realtime: the sim's rate_hz")
    args = parser.parse_args(argv)
    if args.seconds <= 0 or args.switches < 1 or args.swaps < 1:
        parser.error("--seconds must be > 0, --switches and --swaps >= 1")
    apply_ros_defaults()
    work = Path(tempfile.mkdtemp(prefix="bench_graph_"))
    try:
        committee = args.committee or build_committee(work / "committee")
        return (run_realtime if args.realtime else run)(args, committee, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def run_realtime(args: argparse.Namespace, committee: Path, work: Path) -> int:
    """The real-time graph's step rate over ``args.seconds`` and the share of safe-action ticks in that window."""
    sim = {"mode": "realtime", "rate_hz": args.rate_hz, "watchdog_timeout": 0.5, "allow_rate_mismatch": True}
    params = write_params(work / "realtime.yaml", committee, task_id="vel_1.500", sim=sim)
    probe = Probe(control=False)
    graph = Graph(params)
    try:
        wait_until(
            lambda: (probe.status("pacman_policy_1") or {}).get("actions", "0") != "0" and probe.status("pacman_sim"),
            60,
            "the graph to run",
        )
        before = probe.status("pacman_sim")
        rate = probe.sim_rate(args.seconds)
        after = probe.status("pacman_sim")
        rc = graph.stop()
    finally:
        graph.kill()
        probe.close()
    assert before is not None and after is not None
    ticks = int(after["steps"]) - int(before["steps"])
    safe = int(after["safe_action_steps"]) - int(before["safe_action_steps"])
    print(f"real-time graph, rate_hz {args.rate_hz:g}: {rate:.2f} steps/s ({rate / args.rate_hz:.3f} of the clock)")
    print(f"safe-action ticks: {safe} of {ticks} ({safe / max(ticks, 1):.1%}); launcher exit code {rc}")
    return 0 if rc == 0 else 1


def run(args: argparse.Namespace, committee: Path, work: Path) -> int:
    print(f"committee {committee}", file=sys.stderr)
    ref = reference(committee, min(args.seconds, 5.0))
    bare = bare_round_trips(min(args.seconds, 5.0))
    params = write_params(
        work / "graph.yaml", committee, task_id="vel_1.500", sim={"joint_states_every": args.joint_states_every}
    )
    probe = Probe(control=False)
    graph = Graph(params)
    try:
        wait_until(
            lambda: (
                probe.status("pacman_policy_1")
                and probe.status("pacman_policy_1")["actions"] != "0"
                and probe.status("pacman_sim")
            ),
            60,
            "the graph to run",
        )
        rate = probe.sim_rate(args.seconds)

        probe.record_control()
        wait_until(lambda: len(probe.actions) > 100, 10, "control messages")
        mark_obs, mark_act = len(probe.observations), len(probe.actions)
        rate_recorded = probe.sim_rate(min(args.seconds, 3.0))
        obs = {(o.episode, o.step): o for o in probe.observations[mark_obs:] if not (o.terminated or o.truncated)}
        acts = probe.actions[mark_act:]
        to_policy, to_sim = [], []
        for a in acts:
            o, nxt = obs.get((a.episode, a.step)), obs.get((a.episode, a.step + 1))
            if o is not None:
                to_policy.append(stamp_seconds(a.header.stamp) - stamp_seconds(o.header.stamp))
            if nxt is not None:
                to_sim.append(stamp_seconds(nxt.header.stamp) - stamp_seconds(a.header.stamp))

        switch_ms, select_ms = [], []
        for i in range(args.switches):
            target, member = ((0.5, 0), (2.5, 2))[i % 2]
            mark_sel, mark_act = len(probe.selections), len(probe.actions)
            sent = probe.publish_task(parameters=[target])
            first = wait_until(
                lambda: next((a for a in probe.actions[mark_act:] if a.member == member), None),
                10,
                "the new member's first action",
                poll_s=0.001,
            )
            selection = wait_until(
                lambda: next((s for s in probe.selections[mark_sel:] if s.member == member), None), 5, "the selection"
            )
            switch_ms.append(stamp_seconds(first.header.stamp) - sent)
            select_ms.append(stamp_seconds(selection.header.stamp) - sent)
            time.sleep(0.05)

        member, theta = 2, np.array([2.5])  # the last switch selected member 2 on 2.5 m/s
        files = [
            checkpoint_path(committee, load_manifest(committee).members[member]),
            member_checkpoint(committee / MEMBERS_DIR / "bench_swap.safetensors", seed=99),
        ]
        answer_ms, act_ms, worst_gap, median_gap = [], [], [], []
        probe.parameter_client(f"pacman_policy_{member}")
        for i in range(args.swaps):
            path = files[(i + 1) % 2]
            policy = load_policy(path)
            mark_obs, mark_act = len(probe.observations), len(probe.actions)
            t0 = time.time()
            result = probe.set_checkpoint(member, str(path))
            t1 = time.time()
            if not result.successful:
                raise SystemExit(f"swap refused: {result.reason}")
            first_new = wait_until(
                lambda: first_action_of(probe, policy, theta, mark_obs, mark_act),
                20,
                "an action from the new weights",
                poll_s=0.05,
            )
            answer_ms.append(t1 - t0)
            act_ms.append(stamp_seconds(first_new.header.stamp) - t0)
            stamps = np.array([stamp_seconds(o.header.stamp) for o in probe.observations[mark_obs:]])
            gaps = np.diff(stamps)
            worst_gap.append(float(gaps.max()))
            median_gap.append(float(np.median(gaps)))
        rc = graph.stop()
    finally:
        graph.kill()
        probe.close()

    print(
        f"\nreference (one process, no ROS): {ref['rate']:8.0f} steps/s   "
        f"(act {ref['act_us']:.1f} us + step {ref['step_us']:.1f} us)"
    )
    print(
        f"graph, lock-step, 3 members:     {rate:8.0f} steps/s   ratio graph/reference {rate / ref['rate']:.3f}"
        f"   goal >= 1000: {'met' if rate >= 1000 else 'NOT met'}"
    )
    print(f"graph while this process also records the control stream: {rate_recorded:.0f} steps/s")
    print(
        f"bare rclpy round trip (two processes, SingleThreadedExecutor): {percentiles(bare)}, "
        f"{1 / np.mean(bare):.0f} round trips/s; a graph step takes {1 / (rate * np.mean(bare)):.2f} of them"
    )
    print("per-hop latency (message stamps):")
    print(f"  observation -> action (hop + inference)   {percentiles(to_policy)}")
    print(f"  action -> next observation (hop + step)    {percentiles(to_sim)}")
    print(
        f"  (one hop, estimated: observation -> action minus the reference's act time: "
        f"p50 {np.percentile(to_policy, 50) * 1e3 - ref['act_us'] / 1e3:.3f} ms)"
    )
    print(f"task switch: descriptor -> selection          {percentiles(select_ms)}")
    print(f"task switch: descriptor -> new member's action {percentiles(switch_ms)}")
    print(f"checkpoint swap: set -> accepted               {percentiles(answer_ms)}")
    print(f"checkpoint swap: set -> first new action       {percentiles(act_ms)}")
    print(
        f"checkpoint swap: longest step interval around a swap {percentiles(worst_gap)}"
        f" (median interval {np.median(median_gap) * 1e3:.3f} ms)"
    )
    print(f"launcher exit code {rc}")
    if rc != 0:
        print(graph.output()[-5000:], file=sys.stderr)
    return 0 if rc == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
