"""HalfCheetahVel: a K=3 committee against one multi-task policy (K=1) at the same total env steps.

    .venv/bin/python bench/bench_committee_k.py                      # 60k env steps each, about 10 min idle
    .venv/bin/python bench/bench_committee_k.py --total-steps 30000 --episodes 2

Both are trained by the product's own trainer (pacman-train's code path), K=3 on a GIA cover of
the training targets (every member gets total/3 steps), K=1 on all of them (total steps), with the
same SAC settings and seed, then scored on the held-out test targets: the selector's member, and the
best member per target (oracle; for K=1 the two are the same policy).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pacman_ros.rl.evaluate import evaluate_committee, summarize
from pacman_ros.rl.sac import SACConfig
from pacman_ros.rl.trainer import train_committee

FAMILY = "halfcheetah_vel"


def run(k: int, epsilon: float, steps: int, out: Path, args: argparse.Namespace) -> dict:
    cfg = SACConfig(
        learning_starts=args.learning_starts, threads=args.threads, seed=args.seed, matmul_dtype=args.matmul_dtype
    )
    start = time.perf_counter()
    report = train_committee(
        FAMILY, k, epsilon, "gia", steps, out, seed=args.seed, config=cfg, progress=not args.no_progress, force=True
    )
    train_s = time.perf_counter() - start
    results = evaluate_committee(out, "test", args.episodes, args.seed)
    s = summarize(results)
    return {
        "k": k,
        "epsilon": epsilon,
        "steps_per_member": steps,
        "total_steps": k * steps,
        "train_s": train_s,
        "env_steps_per_s": report.env_steps_per_s,
        "coverage_train": report.manifest.coverage,
        "covered_test": s["covered"],
        "test_tasks": s["tasks"],
        "selector": s["selector_return"],
        "oracle": s["oracle_return"],
        "per_task": {r.task_id: r.selected_score.mean_return for r in results},
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--total-steps", type=int, default=60000, help="env steps per committee, all members (default 60000)"
    )
    p.add_argument("--epsilon", type=float, default=0.5, help="K=3 cover radius (0.5 covers [0, 3] with 3 members)")
    p.add_argument("--learning-starts", type=int, default=2000, help="random steps per member (default 2000)")
    p.add_argument("--episodes", type=int, default=3, help="evaluation episodes per member and test target")
    p.add_argument("--threads", type=int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--matmul-dtype", choices=("auto", "float32", "bfloat16"), default="auto")
    p.add_argument("--out", type=Path, help="keep the committees here (default: a temporary directory)")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        base = args.out or Path(tmp)
        rows = [
            run(3, args.epsilon, args.total_steps // 3, base / "k3", args),
            run(1, 1.5, args.total_steps, base / "k1", args),
        ]
    print(
        f"\n{FAMILY}, {args.total_steps} env steps per committee, {args.episodes} episodes per test target, "
        f"seed {args.seed}, matmul {args.matmul_dtype}, load 1m {os.getloadavg()[0]:.2f}"
    )
    print(
        f"{'K':>2} {'steps/member':>12} {'train s':>8} {'steps/s':>8} {'test covered':>12} "
        f"{'selector':>9} {'oracle':>9}"
    )
    for r in rows:
        print(
            f"{r['k']:>2} {r['steps_per_member']:>12} {r['train_s']:>8.0f} {r['env_steps_per_s']:>8.0f} "
            f"{r['covered_test']:>5}/{r['test_tasks']:<6} {r['selector']:>9.1f} {r['oracle']:>9.1f}"
        )
    k3, k1 = rows
    diffs = np.array([k3["per_task"][t] - k1["per_task"][t] for t in k1["per_task"]])
    print(
        f"K=3 selector minus K=1 per test target: mean {diffs.mean():+.1f}, better on {(diffs > 0).sum()}/{len(diffs)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
