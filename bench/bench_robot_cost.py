"""What the deployment stack itself costs on a robot's computer: CPU, memory and input-to-command latency.

    .venv/bin/python bench/bench_robot_cost.py [--seconds 60] [--rate 50] [--k 3 8] [--backends numpy onnx]
                                               [--modes processes composed] [--busy 0 2] [--json OUT.json]
                                               [--observe-standing-by false]

For each committee size K, backend and load it starts the stand-in robot (harness/standin_robot.py) at --rate
and the robot graph of params/halfcheetah_vel_robot.yaml at --rate (ticking on joint_states; allow_rate_mismatch,
as HalfCheetah's period is 0.05 s), enables it, waits --warmup s, then measures over --seconds: each process's
CPU seconds (utime + stime of /proc/PID/stat, children not counted), its resident and proportional memory at
the end (/proc/PID/smaps_rollup), the ticks the bridge counted, and the bridge's input-to-command latency over
the window (p50, p99, max: pacman_ros/robot/latency.py). The stack is the launcher, the bridge, the selector and
the K policy nodes; the stand-in (the robot's own drivers and simulator here) is shown apart. Members are
random-init HalfCheetahVel members of the shipped shape (256x256, harness/tiny_committee.py): what a member
costs does not depend on how well it was trained. --modes runs the graph with a process per member and with the
members in one process (pacman-launch --composed, nodes/policy_host.py); each process's CPU is also split by
thread (the main thread's control loop, Python's other threads, Fast DDS's shared-memory receive thread dds.shm.*,
its event thread dds.ev.*). --busy N runs N `yes > /dev/null` beside the graph. --observe-standing-by false
sets that parameter of every policy (docs/graph.md): a standing-by process then has no observation reader.
Nothing here is a pass or fail; docs/benchmarks.md keeps the figures, dated, with this command.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # harness/ at the root

from harness.domain import claim_domain_id  # noqa: E402
from harness.graph import Graph, Probe, wait_until  # noqa: E402
from harness.tiny_committee import build_committee  # noqa: E402
from pacman_ros.nodes.names import BRIDGE  # noqa: E402
from pacman_ros.tools import export  # noqa: E402

TICKS = os.sysconf("SC_CLK_TCK")
KIB_PER_MIB = 1024  # smaps_rollup reports kB
STANDIN = "stand-in robot"


def committee(scratch: Path, k: int) -> Path:
    """K random-init members covering velocities [0, 3] (one ball each), with their ONNX exports."""
    width = 3.0 / k
    directory = build_committee(scratch / f"k{k}", [width * (i + 0.5) for i in range(k)], epsilon=width / 2)
    assert export.main(["--onnx", str(directory)]) == 0, "the ONNX export"
    return directory


def params(scratch: Path, directory: Path, k: int, backend: str, rate: float, observe_standing_by: bool) -> Path:
    """The shipped robot params file at ``rate``, ticking on joint_states, with K policy sections on ``backend``
    (and ``observe_standing_by``)."""
    doc = yaml.safe_load((REPO / "params" / "halfcheetah_vel_robot.yaml").read_text())
    doc["/**"]["ros__parameters"]["committee"] = str(directory)
    bridge = doc[BRIDGE]["ros__parameters"]
    bridge.update(rate_hz=rate, allow_rate_mismatch=True, tick_on="joint_states")
    for member in range(k):
        section = {"autostart": False, "member": member, "backend": backend, "observe_standing_by": observe_standing_by}
        doc[f"pacman_policy_{member}"] = {"ros__parameters": section}
    path = scratch / f"robot_k{k}_{backend}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def cpu_seconds(pid: int) -> float:
    return cpu_seconds_of(Path(f"/proc/{pid}/stat"))


def cpu_seconds_of(stat: Path) -> float:
    with open(stat) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS  # utime, stime (fields 14 and 15 of stat)


def thread_cpu_seconds(pid: int) -> dict[str, float]:
    """CPU seconds per thread name of one process: the main thread (the control loop) as ``main``, Python's other
    threads (rclpy's executor) under the interpreter's name, Fast DDS's threads under theirs."""
    totals: dict[str, float] = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            name = "main" if task.name == str(pid) else (task / "comm").read_text().strip()
            seconds = cpu_seconds_of(task / "stat")
        except FileNotFoundError:  # the thread ended
            continue
        totals[name] = totals.get(name, 0.0) + seconds
    return totals


def memory_mib(pid: int) -> tuple[float, float]:
    """Resident and proportional set size in MiB."""
    values = {}
    with open(f"/proc/{pid}/smaps_rollup") as f:
        for line in f:
            key, _, rest = line.partition(":")
            if key in ("Rss", "Pss"):
                values[key] = int(rest.split()[0]) / KIB_PER_MIB
    return values["Rss"], values["Pss"]


def bridge_status(probe: Probe, after: int) -> dict[str, str]:
    """The bridge's newest status from index ``after`` of the probe's statuses."""
    return wait_until(lambda: probe.status(BRIDGE, after=after), 10, "a status of the bridge")


@contextmanager
def enabled_graph(
    probe: Probe, graph_file: Path, k: int, rate: float, task: float, composed: bool = False
) -> Iterator[tuple[Graph, subprocess.Popen[bytes]]]:
    """The stand-in robot at ``rate`` and the robot graph of ``graph_file`` (K members; ``composed``: in one
    process), every managed node active, on the task ``task`` and enabled; stopped on exit."""
    standin = subprocess.Popen(
        [sys.executable, "-m", "harness.standin_robot", "--ros-args", "-p", f"rate_hz:={rate}"], cwd=REPO
    )
    graph = Graph(graph_file, *(["--composed"] if composed else []))
    try:
        graph.wait_line(rf"\[launch\] .*all {k + 1} managed nodes active", 120)
        probe.publish_task(parameters=[task])
        done = probe.enable_bridge()
        assert done.success, done.message
        yield graph, standin
    finally:
        graph.stop()
        probe.withdraw_task()
        standin.terminate()
        standin.wait(timeout=10)


def measure(probe: Probe, graph_file: Path, args: argparse.Namespace, k: int, composed: bool) -> dict[str, Any]:
    with enabled_graph(probe, graph_file, k, args.rate, 1.5, composed) as (graph, standin):
        time.sleep(args.warmup)
        pids = {"launcher": graph.process.pid, **graph.pids(), STANDIN: standin.pid}
        first = bridge_status(probe, len(probe.statuses))
        start = {name: cpu_seconds(pid) for name, pid in pids.items()}
        threads_start = {name: thread_cpu_seconds(pid) for name, pid in pids.items()}
        began = time.monotonic()
        time.sleep(args.seconds)
        last = bridge_status(probe, len(probe.statuses))
        elapsed = time.monotonic() - began
        cpu = {name: cpu_seconds(pid) - start[name] for name, pid in pids.items()}
        threads = {}
        for name, pid in pids.items():
            now = thread_cpu_seconds(pid)
            threads[name] = {t: s - threads_start[name].get(t, 0.0) for t, s in now.items()}
        memory = {name: memory_mib(pid) for name, pid in pids.items()}
    ticks = int(last["observations"]) - int(first["observations"])
    commands = int(last["commands"]) - int(first["commands"])
    rows = {
        n: {"cpu_s": cpu[n], "rss_mib": memory[n][0], "pss_mib": memory[n][1], "threads_cpu_s": threads[n]} for n in cpu
    }
    standin_row = rows.pop(STANDIN)  # the robot's, not the stack's
    stack_cpu = sum(r["cpu_s"] for r in rows.values())
    return {
        "seconds": elapsed,
        "ticks": ticks,
        "commands": commands,
        "processes": rows,
        "standin": standin_row,
        "stack_cpu_s": stack_cpu,
        "stack_cpu_ms_per_tick": 1e3 * stack_cpu / max(ticks, 1),
        "stack_core_percent": 100 * stack_cpu / elapsed,
        "stack_rss_mib": sum(r["rss_mib"] for r in rows.values()),
        "stack_pss_mib": sum(r["pss_mib"] for r in rows.values()),
        "latency_ms": {q: float(last.get(f"input_to_command_{q}_ms", "nan")) for q in ("p50", "p99", "max")},
        "latency_samples": int(last.get("input_to_command_samples", 0)),
    }


def report(name: str, row: dict[str, Any]) -> None:
    s = row["seconds"]
    print(f"\n{name}: {row['ticks']} ticks, {row['commands']} commands in {s:.1f} s")
    print("| process | CPU (% of a core) | CPU ms per tick | RSS (MiB) | PSS (MiB) |")
    print("| --- | --- | --- | --- | --- |")
    for process, p in row["processes"].items():
        ms = 1e3 * p["cpu_s"] / max(row["ticks"], 1)
        print(f"| {process} | {100 * p['cpu_s'] / s:.2f} | {ms:.3f} | {p['rss_mib']:.0f} | {p['pss_mib']:.0f} |")
    print(
        f"| **stack** | **{row['stack_core_percent']:.2f}** | **{row['stack_cpu_ms_per_tick']:.3f}** | "
        f"**{row['stack_rss_mib']:.0f}** | **{row['stack_pss_mib']:.0f}** |"
    )
    print("CPU by thread (% of a core; threads under 0.01 % left out):")
    for process, p in row["processes"].items():
        shares = sorted(((100 * c / s, t) for t, c in p["threads_cpu_s"].items()), reverse=True)
        print(f"  {process}: " + ", ".join(f"{t} {share:.2f}" for share, t in shares if share >= 0.01))
    t = row["standin"]
    share = 100 * t["cpu_s"] / s
    print(f"| {STANDIN} (not the stack) | {share:.2f} | | {t['rss_mib']:.0f} | {t['pss_mib']:.0f} |")
    lat = row["latency_ms"]
    print(
        f"input to command: p50 {lat['p50']:.3f} ms, p99 {lat['p99']:.3f} ms, max {lat['max']:.3f} ms "
        f"({row['latency_samples']} commands)"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="the measured window")
    parser.add_argument("--warmup", type=float, default=5.0, help="seconds after enable before the window")
    parser.add_argument("--rate", type=float, default=50.0, help="control rate (Hz) of the bridge and the robot")
    parser.add_argument("--k", type=int, nargs="+", default=[3, 8], help="committee sizes")
    parser.add_argument("--backends", nargs="+", default=["numpy", "onnx"], choices=["numpy", "onnx"])
    parser.add_argument("--busy", type=int, nargs="+", default=[0, 2], help="busy loops beside the graph")
    parser.add_argument(
        "--modes",
        nargs="+",
        default=["processes", "composed"],
        choices=["processes", "composed"],
        help="a process per member, and the members in one process (pacman-launch --composed)",
    )
    parser.add_argument(
        "--observe-standing-by",
        choices=["true", "false"],
        default="true",
        help="the policies' observe_standing_by (false: a process none of whose members acts drops its reader)",
    )
    parser.add_argument("--json", type=Path, help="write every figure here too")
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    domain, _lock = claim_domain_id()
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    with open("/proc/cpuinfo") as f:
        cpu_model = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), "")
    print(f"{cpu_model}, {os.cpu_count()} CPUs, {platform.python_version()}, numpy {np.__version__}")
    probe = Probe(control=False)  # no reader of the control stream: the bridge sends to the graph's only
    results: dict[str, Any] = {"cpu": cpu_model, "cpus": os.cpu_count(), "rate_hz": args.rate, "runs": {}}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            scratch = Path(tmp)
            for k in args.k:
                directory = committee(scratch, k)
                for backend in args.backends:
                    for mode in args.modes:
                        for busy in args.busy:
                            loops = [subprocess.Popen(["yes"], stdout=subprocess.DEVNULL) for _ in range(busy)]
                            try:
                                observe = args.observe_standing_by == "true"
                                graph_file = params(scratch, directory, k, backend, args.rate, observe)
                                row = measure(probe, graph_file, args, k, composed=mode == "composed")
                            finally:
                                for loop in loops:
                                    loop.kill()
                            name = f"K={k}, {backend}, {mode}, {busy} busy loops"
                            report(name, row)
                            results["runs"][name] = row
    finally:
        probe.close()
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
