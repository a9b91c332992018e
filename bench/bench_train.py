"""pacman-train throughput as users run it, against the CleanRL-style reference, measured in the same run.

    .venv/bin/python bench/bench_train.py                  # K=3 HalfCheetahVel, 4,600 steps per member
    .venv/bin/python bench/bench_train.py --steps 2600     # shorter

Ours: the real `pacman-train` command (a fresh process, its defaults, --learning-starts 1000), timed from
its own training_log.csv: env steps of all members per second between the first episode that ends after
the warm-up and the last one (steady state, every step also updating). The reference: bench/cleanrl_sac.py
(one env, 256x256, batch 256) at 1 and 2 torch threads, each in a fresh process, timed over the same
steady-state window; the baseline is its best thread count. The load average is printed beside each figure.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from pacman_ros.committee.directory import LOG_NAME

REPO = Path(__file__).resolve().parents[1]
EPISODE = 200  # HalfCheetahVel episode length: the log has one row per member every 200 steps


def ours(
    k: int,
    steps: int,
    learning_starts: int,
    threads: int,
    cover: Sequence[str] = ("--family", "halfcheetah_vel", "--epsilon", "0.5", "--method", "gia"),
    episode: int = EPISODE,
) -> float:
    """Env steps/s of one real pacman-train run (``cover``: its family and cover arguments, and any other
    options), in the steady state its training_log.csv shows (episodes of ``episode`` steps)."""
    with tempfile.TemporaryDirectory() as tmp:
        command = [sys.executable, "-m", "pacman_ros.tools.train", *cover, "--k", str(k), "--steps", str(steps),
                   "--learning-starts", str(learning_starts), "--threads", str(threads), "--out", tmp,
                   "--no-progress"]  # fmt: skip
        subprocess.run(command, check=True, capture_output=True, cwd=REPO)
        with open(Path(tmp) / LOG_NAME, newline="") as f:
            rows = [r for r in csv.DictReader(f) if int(r["member_step"]) > learning_starts + episode]
    first = min(int(r["member_step"]) for r in rows)
    window = [r for r in rows if int(r["member_step"]) > first]
    t0 = max(float(r["wall_s"]) for r in rows if int(r["member_step"]) == first)
    t1 = max(float(r["wall_s"]) for r in window)
    return k * (max(int(r["member_step"]) for r in window) - first) / (t1 - t0)


def reference(threads: int, steps: int, learning_starts: int) -> float:
    import torch

    sys.path.insert(0, str(REPO / "bench"))
    from cleanrl_sac import CleanRLSAC

    torch.set_num_threads(threads)
    sac = CleanRLSAC("HalfCheetah-v5", learning_starts=learning_starts, buffer_size=steps + 10)
    sac.run(learning_starts + EPISODE)
    start = time.perf_counter()
    sac.run(steps - learning_starts - 2 * EPISODE)
    return (steps - learning_starts - 2 * EPISODE) / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--k", type=int, default=3, help="committee size (default 3)")
    p.add_argument("--steps", type=int, default=4600, help="env steps per member (default 4600)")
    p.add_argument("--learning-starts", type=int, default=1000, help="warm-up steps (default 1000)")
    p.add_argument("--threads", type=int, default=min(2, os.cpu_count() or 1), help="pacman-train --threads")
    p.add_argument("--reference", type=int, help=argparse.SUPPRESS)  # internal: one reference run, N threads
    args = p.parse_args(argv)
    if args.reference:
        print(json.dumps({"rate": reference(args.reference, args.steps, args.learning_starts)}))
        return 0
    print(
        f"HalfCheetahVel, {args.steps} steps per member, learning starts {args.learning_starts}, {os.cpu_count()} cores"
    )
    results = {}
    for name in ("reference t=1", "reference t=2", f"pacman-train K={args.k} --threads {args.threads}"):
        load = os.getloadavg()[0]
        if name.startswith("reference"):
            command = [sys.executable, __file__, "--reference", name[-1], "--steps", str(args.steps),
                       "--learning-starts", str(args.learning_starts)]  # fmt: skip
            done = subprocess.run(command, check=True, capture_output=True, text=True, cwd=REPO)
            rate = float(json.loads(done.stdout.splitlines()[-1])["rate"])
        else:
            rate = ours(args.k, args.steps, args.learning_starts, args.threads)
        results[name] = rate
        print(f"{name:<32} {rate:8.1f} env steps/s  (load 1m {max(load, os.getloadavg()[0]):.2f})", flush=True)
    best = max(v for n, v in results.items() if n.startswith("reference"))
    ratio = results[f"pacman-train K={args.k} --threads {args.threads}"] / best
    print(f"pacman-train / best reference: {ratio:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
