"""The robot graph's cost at two commits, in alternating rounds on one machine: what a change did to it.

    .venv/bin/python bench/bench_robot_cost_ab.py BEFORE [--rounds 5] [--seconds 30]
                                                 [--setting "--k 3 --modes processes" ...] [--json OUT.json]

BEFORE is a commit (a tag, a hash); the other side is this checkout. BEFORE's tree is checked out in a temporary
git worktree, and this checkout's bench/bench_robot_cost.py is run in both trees (each tree's nodes, the same
measurement), before then after, setting by setting, ``--rounds`` times. A VM's speed drifts over minutes (the
2026-12-24 runs in docs/benchmarks.md moved 1.6x within one run), so a round's two runs are a pair, and the
figure is the after/before ratio per round: its mean and 95 % t interval over the rounds. Idle machine, numpy
backend, no busy loops. Nothing here is a pass or fail; docs/benchmarks.md keeps the figures, dated, with this
command.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from worktree import worktree_at  # noqa: E402

from pacman_ros.experiments.statistics import mean_ci  # noqa: E402

SETTINGS = ["--k 3 --modes processes", "--k 8 --modes composed"]


def figures(path: Path) -> dict[str, float]:
    """A run's stack, bridge and policy processes' CPU ms per tick, its input-to-command p50 and p99 (ms), and in
    % of a core the policy processes' executor threads (their status, services and timers: what a standing-by
    member costs beyond DDS) and the selector."""
    run = next(iter(json.loads(path.read_text())["runs"].values()))
    ticks, seconds, processes = max(run["ticks"], 1), run["seconds"], run["processes"]
    members = [p for name, p in processes.items() if name.startswith("pacman_polic")]
    executors = sum(p["threads_cpu_s"].get("python", 0.0) for p in members)  # the non-main Python threads
    return {
        "stack": run["stack_cpu_ms_per_tick"],
        "bridge": 1e3 * processes["pacman_robot_bridge"]["cpu_s"] / ticks,
        "policies": 1e3 * sum(p["cpu_s"] for p in members) / ticks,
        "p50": run["latency_ms"]["p50"],
        "p99": run["latency_ms"]["p99"],
        "policy executors %": 100 * executors / seconds,
        "selector %": 100 * processes["pacman_selector"]["cpu_s"] / seconds,
    }


def measure(tree: Path, setting: str, args: argparse.Namespace, out: Path) -> dict[str, float]:
    command = [sys.executable, "bench/bench_robot_cost.py", "--seconds", str(args.seconds), "--backends", "numpy"]
    command += [*setting.split(), "--busy", "0", "--json", str(out)]
    subprocess.run(command, cwd=tree, check=True, stdout=subprocess.DEVNULL)
    return figures(out)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("before", help="the commit to compare this checkout with")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=30.0, help="each run's measured window")
    parser.add_argument("--setting", action="append", help=f"bench_robot_cost.py options (default: {SETTINGS})")
    parser.add_argument("--json", type=Path, help="write every run's figures here too")
    args = parser.parse_args()
    settings = args.setting or SETTINGS
    runs: dict[str, dict[str, list[dict[str, float]]]] = {s: {"before": [], "after": []} for s in settings}
    with tempfile.TemporaryDirectory() as tmp, worktree_at(args.before) as before:
        shutil.copy(REPO / "bench" / "bench_robot_cost.py", before / "bench" / "bench_robot_cost.py")
        for round_ in range(args.rounds):
            for setting in settings:
                for side, tree in (("before", before), ("after", REPO)):
                    row = measure(tree, setting, args, Path(tmp) / f"{side}.json")
                    runs[setting][side].append(row)
                    figures_text = ", ".join(f"{k} {v:.3f}" for k, v in row.items())
                    print(f"round {round_ + 1}, {setting}, {side}: {figures_text}")
    summary: dict[str, Any] = {}
    for setting, sides in runs.items():
        print(f"\n{setting}: after / before over {args.rounds} rounds (CPU in ms per tick or %, latency in ms)")
        print("| figure | before | after | after / before |")
        print("| --- | --- | --- | --- |")
        summary[setting] = {}
        for name in sides["before"][0]:
            b = [r[name] for r in sides["before"]]
            a = [r[name] for r in sides["after"]]
            ratio = mean_ci([x / y if y else float("nan") for x, y in zip(a, b, strict=True)])
            summary[setting][name] = {"before": b, "after": a, "ratio": ratio}
            spread = f" ± {ratio['ci95']:.2f}" if ratio.get("ci95") is not None else ""
            print(f"| {name} | {min(b):.2f}-{max(b):.2f} | {min(a):.2f}-{max(a):.2f} | {ratio['mean']:.2f}{spread} |")
    if args.json:
        args.json.write_text(json.dumps({"before": args.before, "rounds": args.rounds, "settings": summary}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
