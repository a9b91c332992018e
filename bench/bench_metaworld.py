"""Meta-World MT50: a gradient-coverage committee against a KMeans++ committee at the same budget.

    .venv/bin/python bench/bench_metaworld.py --steps 8000 --episodes 1 --out out/bench_metaworld

1. Clusters: the 30 training tasks' official Phi-3 embeddings covered with K=3, epsilon 0.8 by gradient
   coverage and by KMeans++, cluster sizes printed beside the paper's released ones (11, 15, 12).
2. Committees: both methods cover the MiniLM embeddings (metaworld_mt50) with the same K and epsilon,
   train one SAC member per cluster with the same steps, network and seed, and are scored on all 50
   tasks (30 train, 20 held out): success rate of the selector's member and of the best member (oracle).
The KMeans++ committee is the reference measured in the same run. Small budgets give about 0 success:
the numbers are what this run measured, nothing else.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

from pacman_ros.committee import build_cover
from pacman_ros.rl.evaluate import evaluate_committee, summarize
from pacman_ros.rl.sac import SACConfig
from pacman_ros.rl.trainer import TrainingError, train_committee
from pacman_ros.tasks.family import TASK_SPLITS
from pacman_ros.tasks.registry import get_family

PAPER_PHI3_SIZES = (11, 15, 12)  # the paper's released clusters at K=3, epsilon 0.8 (DESIGN section 2)
METHODS = ("gradient", "kmeans")


def cluster_sizes(family_name: str, k: int, epsilon: float, seed: int) -> dict[str, dict]:
    """Cover sizes and coverage of a family's training tasks by each method."""
    params = get_family(family_name).params_matrix("train")
    out = {}
    for method in METHODS:
        cover = build_cover(params, k, epsilon, method=method, seed=seed)
        out[method] = {"sizes": [len(m) for m in cover.memberships], "coverage": cover.coverage}
    return out


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            return next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        return platform.processor() or "unknown"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="bench_metaworld", description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=8000, help="env steps per member (default 8000)")
    p.add_argument("--k", type=int, default=3, help="committee size (default 3)")
    p.add_argument(
        "--epsilon",
        type=float,
        default=0.10,
        help="cover radius on the MiniLM embeddings (default 0.10: the smallest full gradient cover at K=3)",
    )
    p.add_argument("--phi3-epsilon", type=float, default=0.8, help="cover radius on the Phi-3 embeddings (default 0.8)")
    p.add_argument("--episodes", type=int, default=1, help="evaluation episodes per member and task (default 1)")
    p.add_argument("--hidden", default="64,64", help="hidden widths (default 64,64)")
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--learning-starts", type=int, default=1000)
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1: the cores are shared)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="out/bench_metaworld", help="committees and results.json go here")
    args = p.parse_args(argv)
    if min(args.steps, args.k, args.episodes, args.batch_size, args.learning_starts, args.threads) < 1:
        p.error("--steps, --k, --episodes, --batch-size, --learning-starts and --threads must be >= 1")
    hidden = tuple(int(w) for w in args.hidden.split(","))
    out = Path(args.out)
    doc: dict = {
        "settings": vars(args),
        "hardware": {"cpu": cpu_name(), "cores": os.cpu_count(), "load_avg_start": os.getloadavg()[0]},
    }

    try:
        doc["phi3_clusters"] = cluster_sizes("metaworld_mt50_phi3", args.k, args.phi3_epsilon, args.seed)
    except (OSError, ValueError) as err:  # the shared embeddings file may be absent on another machine
        doc["phi3_clusters"] = {"skipped": str(err)}
    doc["minilm_clusters"] = cluster_sizes("metaworld_mt50", args.k, args.epsilon, args.seed)
    print(f"Phi-3 clusters, K={args.k}, epsilon {args.phi3_epsilon} (paper's released: {PAPER_PHI3_SIZES}):")
    for method, c in doc["phi3_clusters"].items():
        print(
            f"  {method:<9} {c}"
            if method == "skipped"
            else f"  {method:<9} sizes {sorted(c['sizes'], reverse=True)}, coverage {c['coverage']:.2f}"
        )
    print(f"MiniLM clusters, K={args.k}, epsilon {args.epsilon}:")
    for method, c in doc["minilm_clusters"].items():
        print(f"  {method:<9} sizes {sorted(c['sizes'], reverse=True)}, coverage {c['coverage']:.2f}")

    results: dict[str, dict] = {}
    for method in METHODS:
        config = SACConfig(
            hidden=hidden,
            batch_size=args.batch_size,
            learning_starts=args.learning_starts,
            threads=args.threads,
            seed=args.seed,
        )
        start = time.perf_counter()
        try:
            report = train_committee(
                "metaworld_mt50",
                args.k,
                args.epsilon,
                method,
                args.steps,
                out / method,
                seed=args.seed,
                config=config,
                progress=True,
                force=True,
            )
        except TrainingError as err:
            results[method] = {"error": str(err)}
            print(f"{method}: no committee: {err}", file=sys.stderr)
            continue
        train_s = time.perf_counter() - start
        start = time.perf_counter()
        evals = evaluate_committee(out / method, "all", args.episodes, args.seed)
        results[method] = {
            "train_s": train_s,
            "eval_s": time.perf_counter() - start,
            "env_steps_per_s": report.env_steps_per_s,
            "uncovered_train": report.uncovered,
            "tasks": {
                r.task_id: {
                    "split": r.split,
                    "covered": r.covered,
                    "selected": r.selected,
                    "oracle": r.oracle,
                    "selector_success": r.selected_score.success_rate,
                    "oracle_success": r.oracle_score.success_rate,
                    "selector_return": r.selected_score.mean_return,
                    "oracle_return": r.oracle_score.mean_return,
                }
                for r in evals
            },
            "summary": {split: summarize([r for r in evals if r.split == split]) for split in TASK_SPLITS},
        }
    doc["committees"] = results
    doc["hardware"]["load_avg_end"] = os.getloadavg()[0]
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(doc, indent=1))

    trained = [m for m in METHODS if "tasks" in results[m]]
    print(f"\nsuccess rate per task ({args.episodes} episode(s) per member and task; {args.steps} steps per member)")
    print(f"{'task':<26} {'split':<5} " + " ".join(f"{m + ' sel':>13} {m + ' orc':>13}" for m in trained))
    if trained:
        for task_id, first in results[trained[0]]["tasks"].items():
            cells = []
            for m in trained:
                t = results[m]["tasks"][task_id]
                mark = "" if t["covered"] else "*"
                cells.append(f"{t['selector_success']:>12.0%}{mark or ' '} {t['oracle_success']:>13.0%}")
            print(f"{task_id:<26} {first['split']:<5} " + " ".join(cells))
    print("(* the task lies outside every epsilon-ball of that committee; the selector still picks the nearest)")
    print(
        f"\n{'committee':<10} {'split':<5} {'covered':>7} {'selector':>9} {'oracle':>7} {'train s':>8} {'steps/s':>8}"
    )
    for m in METHODS:
        r = results[m]
        if "summary" not in r:
            print(f"{m:<10} no committee: {r['error']}")
            continue
        for split, s in r["summary"].items():
            print(
                f"{m:<10} {split:<5} {s['covered']:>3}/{s['tasks']:<3} {s['selector_success']:>9.3f} "
                f"{s['oracle_success']:>7.3f} {r['train_s']:>8.0f} {r['env_steps_per_s']:>8.0f}"
            )
    if len(trained) == 2:
        for split in TASK_SPLITS:
            g, k = (results[m]["summary"][split] for m in METHODS)
            print(
                f"{split}: gradient - kmeans success, selector {g['selector_success'] - k['selector_success']:+.3f}, "
                f"oracle {g['oracle_success'] - k['oracle_success']:+.3f}"
            )
    print(
        f"hardware: {doc['hardware']['cpu']}, {doc['hardware']['cores']} cores, load average "
        f"{doc['hardware']['load_avg_start']:.1f} -> {doc['hardware']['load_avg_end']:.1f}; "
        f"results: {out / 'results.json'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
