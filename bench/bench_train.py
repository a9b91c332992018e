"""pacman-train throughput as users run it, against the CleanRL-style reference, measured in the same run.

    .venv/bin/python bench/bench_train.py                  # K=3 HalfCheetahVel, 4,600 steps per member
    .venv/bin/python bench/bench_train.py --steps 2600     # shorter

Ours: the real `pacman-train` command (a fresh process, its defaults, --learning-starts 1000), timed from
its own training_log.csv: env steps of all members per second between the first episode that ends after
the warm-up and the last one (steady state, every step also updating). The reference: bench/cleanrl_sac.py
(one env, 256x256, batch 256) at 1 and 2 torch threads, each in a fresh process, timed over the same
steady-state window; the baseline is its best thread count. The load average is printed beside each figure.

Then the update's arithmetic: its GFLOP counted from the layer shapes (``update_gflop``), the GFLOP/s each run
achieved (updates per second: env steps/s / K for pacman-train, env steps/s for the reference), beside what one
torch.baddbmm of the hidden layer's shape reaches on the same threads in this run (``matmul_rate``), in float32
and, where the CPU has native bf16 (avx512_bf16 or amx_bf16), for ``--matmul-dtype bfloat16`` too.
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
from pacman_ros.sim.env import make_env
from pacman_ros.tasks.registry import get_family

REPO = Path(__file__).resolve().parents[1]
EPISODE = 200  # HalfCheetahVel episode length: the log has one row per member every 200 steps
BATCH, HIDDEN = 256, (256, 256)  # pacman-train's defaults and the reference's


def update_gflop(k: int, obs: int, param: int, act: int, batch: int = BATCH, hidden: Sequence[int] = HIDDEN) -> float:
    """GFLOP of one SAC update of K members (2 per multiply-add), from the layer shapes: the critic loss (the
    actor forward on the next states, both target critics forward, both critics forward and backward) and the
    actor loss (the actor forward and backward, both critics forward and backward to their input). A backward
    pass counts twice its forward (weights' and inputs' gradients), once where only the input's is needed; the
    entropy temperature and the target update are left out (elementwise)."""

    def macs(sizes: Sequence[int]) -> int:
        return sum(a * b for a, b in zip(sizes[:-1], sizes[1:], strict=False))

    actor, critic = macs((obs + param, *hidden, 2 * act)), macs((obs + param + act, *hidden, 1))
    per_sample = actor * (1 + 3) + critic * (2 * 1 + 2 * 3) + critic * 2 * 2
    return 2.0 * batch * k * per_sample / 1e9


def matmul_rate(k: int, dtype: str, threads: int, seconds: float = 1.0) -> float:
    """GFLOP/s of torch.baddbmm on the hidden layer's shape for K members' twin critics, (2K, batch, 256) x
    (2K, 256, 256), on ``threads`` threads, as the ensemble's networks call it."""
    import torch

    torch.set_num_threads(threads)
    kind = {"float32": torch.float32, "bfloat16": torch.bfloat16}[dtype]
    width = HIDDEN[-1]
    x, w, b = (torch.randn(2 * k, *shape, dtype=kind) for shape in ((BATCH, width), (width, width), (1, width)))
    for _ in range(10):
        torch.baddbmm(b, x, w)
    calls, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        torch.baddbmm(b, x, w)
        calls += 1
    return 2.0 * 2 * k * BATCH * width * width * calls / (time.perf_counter() - start) / 1e9


def native_bf16() -> bool:
    with open("/proc/cpuinfo") as f:
        flags = next((line.split(":", 1)[1].split() for line in f if line.startswith("flags")), [])
    return "avx512_bf16" in flags or "amx_bf16" in flags


def ours(
    k: int,
    steps: int,
    learning_starts: int,
    threads: int,
    cover: Sequence[str] = ("--family", "halfcheetah_vel", "--epsilon", "0.5", "--method", "gia"),
    episode: int = EPISODE,
    extra: Sequence[str] = (),
) -> float:
    """Env steps/s of one real pacman-train run (``cover``: its family and cover arguments, and any other
    options), in the steady state its training_log.csv shows (episodes of ``episode`` steps)."""
    with tempfile.TemporaryDirectory() as tmp:
        command = [sys.executable, "-m", "pacman_ros.tools.train", *cover, "--k", str(k), "--steps", str(steps),
                   "--learning-starts", str(learning_starts), "--threads", str(threads), "--out", tmp,
                   "--no-progress", *extra]  # fmt: skip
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
    dtypes = ["float32", *(["bfloat16"] if native_bf16() else [])]
    trains = {f"pacman-train K={args.k} --threads {args.threads} {dtype}": dtype for dtype in dtypes}
    results = {}
    for name in ("reference t=1", "reference t=2", *trains):
        load = os.getloadavg()[0]
        if name.startswith("reference"):
            command = [sys.executable, __file__, "--reference", name[-1], "--steps", str(args.steps),
                       "--learning-starts", str(args.learning_starts)]  # fmt: skip
            done = subprocess.run(command, check=True, capture_output=True, text=True, cwd=REPO)
            rate = float(json.loads(done.stdout.splitlines()[-1])["rate"])
        else:
            extra = ("--matmul-dtype", trains[name])
            rate = ours(args.k, args.steps, args.learning_starts, args.threads, extra=extra)
        results[name] = rate
        print(f"{name:<40} {rate:8.1f} env steps/s  (load 1m {max(load, os.getloadavg()[0]):.2f})", flush=True)
    best_threads = max((1, 2), key=lambda t: results[f"reference t={t}"])
    best = results[f"reference t={best_threads}"]
    family = get_family("halfcheetah_vel")
    env = make_env(family)
    dims = (env.observation_space.shape[0], family.param_dim, env.action_space.shape[0])
    env.close()
    ours_gflop, reference_gflop = update_gflop(args.k, *dims), update_gflop(1, dims[0], 0, dims[2])
    print(f"\none update: {ours_gflop:.2f} GFLOP for K={args.k}, {reference_gflop:.3f} for the reference (shapes)")
    print(f"reference at t={best_threads}: {best * reference_gflop:.1f} GFLOP/s achieved")
    for name, dtype in trains.items():
        rate = matmul_rate(args.k, dtype, args.threads)
        achieved = results[name] / args.k * ours_gflop
        print(
            f"{name}: {results[name] / best:.2f}x the best reference; {achieved:.1f} GFLOP/s achieved, "
            f"{100 * achieved / rate:.0f} % of {dtype} baddbmm's {rate:.1f} GFLOP/s on {args.threads} threads"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
