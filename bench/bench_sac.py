"""Training throughput: our batched-ensemble SAC against a CleanRL-style SAC, measured in the same run.

    .venv/bin/python bench/bench_sac.py                 # K=3, 1000 timed steps after 2,000, 2 rounds
    .venv/bin/python bench/bench_sac.py --steps 2000 --rounds 3
    .venv/bin/python bench/bench_sac.py --threads 1 --dtypes bfloat16 --with-k1 --with-layer-norm   # LN critics' cost

Both train HalfCheetah-v5 with 256x256 MLPs, batch 256 and one gradient step per env step per
network (the same update-to-data ratio). Throughput = env steps per second summed over all
members (each with its own env and its own update), timed after the warm-up, when every step also
updates. The reference runs at 1 and 2 torch threads, plain (the baseline: its best thread count) and
with denormals flushed to zero as ours does by default (SACConfig.flush_denormal: a second ratio); rounds
alternate reference and ours so a change in machine load hits both, and the load average is
printed beside every figure (other people's work on a shared machine moves these numbers). Every
measurement runs in a fresh interpreter, so no variant inherits another's process state.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cleanrl_sac import CleanRLSAC  # noqa: E402

from pacman_ros.rl.rollout import LockstepRunner  # noqa: E402
from pacman_ros.rl.sac import EnsembleSAC, SACConfig  # noqa: E402

ENV_ID = "HalfCheetah-v5"


def reference(threads: int, warmup: int, settle: int, steps: int, flush_denormal: bool = False) -> float:
    torch.set_num_threads(threads)
    torch.set_flush_denormal(flush_denormal)  # process-wide: ours turns it on, so every reference run sets it
    sac = CleanRLSAC(ENV_ID, learning_starts=warmup, buffer_size=warmup + settle + steps + 10)
    sac.run(warmup + 2 + settle)
    start = time.perf_counter()
    sac.run(steps)
    return steps / (time.perf_counter() - start)


def ours(k: int, dtype: str, threads: int, warmup: int, settle: int, steps: int, layer_norm: bool = False) -> float:
    envs = [gym.make(ENV_ID) for _ in range(k)]
    space = envs[0].action_space
    cfg = SACConfig(learning_starts=warmup, matmul_dtype=dtype, threads=threads, critic_layer_norm=layer_norm)
    learner = EnsembleSAC(
        k,
        envs[0].observation_space.shape[0],
        space.shape[0],
        np.zeros((1, 0)),
        space.low,
        space.high,
        cfg,
        capacity=warmup + settle + steps + 10,
    )
    runner = LockstepRunner(learner, envs, [[0]] * k, lambda env, i: None)
    runner.run(warmup + 1 + settle)
    start = time.perf_counter()
    runner.run(steps)
    return k * steps / (time.perf_counter() - start)


def measure_in_fresh_process(spec: tuple, args: argparse.Namespace) -> float:
    """One variant in its own interpreter: run in one process, later variants measured 7-15 % slower than the
    same variant first (allocator and thread-pool state left behind), which skewed whichever ran last."""
    command = [
        sys.executable,
        __file__,
        "--measure",
        json.dumps(spec),
        "--warmup",
        str(args.warmup),
        "--settle",
        str(args.settle),
        "--steps",
        str(args.steps),
    ]
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    return float(json.loads(done.stdout.strip().splitlines()[-1])["rate"])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--k", type=int, default=3, help="committee size of our batched ensemble (default 3)")
    p.add_argument("--steps", type=int, default=1000, help="timed training steps per run (default 1000)")
    p.add_argument("--warmup", type=int, default=500, help="random-action steps before timing (default 500)")
    p.add_argument(
        "--settle",
        type=int,
        default=1500,
        help="training steps after the warm-up, not timed (default 1500): the first updates run faster "
        "than a long run's, before small values in the optimiser state turn denormal",
    )
    p.add_argument("--rounds", type=int, default=2, help="alternating rounds; the best of each is kept (default 2)")
    p.add_argument("--threads", default="1,2", help="thread counts to try for every variant (default 1,2)")
    p.add_argument("--dtypes", default="bfloat16,float32", help="our matmul precisions to measure")
    p.add_argument("--with-k1", action="store_true", help="also measure ours with K=1 (no batching across members)")
    p.add_argument(
        "--with-layer-norm",
        action="store_true",
        help="also measure ours with layer-normalised critics (SACConfig.critic_layer_norm): its cost per step",
    )
    p.add_argument("--measure", help=argparse.SUPPRESS)  # internal: one variant as JSON, run in a fresh process
    args = p.parse_args(argv)
    if args.measure:
        spec = json.loads(args.measure)
        rate = (
            reference(spec[1], args.warmup, args.settle, args.steps, spec[2])
            if spec[0] == "ref"
            else ours(spec[1], spec[2], spec[3], args.warmup, args.settle, args.steps, *spec[4:])
        )
        print(json.dumps({"rate": rate}))
        return 0
    threads = [int(t) for t in args.threads.split(",")]
    # The reference also runs with denormals flushed (ours does by default): the baseline is the best of both.
    variants: list[tuple[str, tuple]] = [
        (f"reference{' ftz' if ftz else ''} t={t}", ("ref", t, ftz)) for ftz in (False, True) for t in threads
    ]
    for dtype in args.dtypes.split(","):
        ks = [args.k, 1] if args.with_k1 and args.k != 1 else [args.k]
        variants += [(f"ours K={k} {dtype} t={t}", ("ours", k, dtype, t)) for k in ks for t in threads]
        if args.with_layer_norm:
            variants += [(f"ours K={k} {dtype} t={t} LN", ("ours", k, dtype, t, True)) for k in ks for t in threads]
    best: dict[str, tuple[float, float]] = {}
    print(
        f"{ENV_ID}: {args.steps} timed steps after {args.warmup} warm-up and {args.settle} untimed training steps, "
        f"torch {torch.__version__}, "
        f"{os.cpu_count()} cores"
    )
    print(f"{'round':>5}  {'variant':<28} {'env steps/s':>11}  {'load 1m':>7}")
    for r in range(args.rounds):
        for name, spec in variants:
            load = os.getloadavg()[0]
            rate = measure_in_fresh_process(spec, args)
            load = max(load, os.getloadavg()[0])
            print(f"{r:>5}  {name:<28} {rate:>11.1f}  {load:>7.2f}", flush=True)
            if rate > best.get(name, (0.0, 0.0))[0]:
                best[name] = (rate, load)
    # The reference is the plain one at its best thread count; the flushed one is shown beside it.
    ref_best = max(v[0] for n, v in best.items() if n.startswith("reference t="))
    ftz_best = max(v[0] for n, v in best.items() if n.startswith("reference ftz"))
    print(
        f"\nbest of {args.rounds} rounds; baselines: the plain reference at its best thread count "
        f"({ref_best:.1f} env steps/s) and the reference with denormals flushed ({ftz_best:.1f})"
    )
    print(f"{'variant':<28} {'env steps/s':>11}  {'vs reference':>12}  {'vs ref ftz':>10}  {'load 1m':>7}")
    for name, (rate, load) in best.items():
        print(f"{name:<28} {rate:>11.1f}  {rate / ref_best:>11.2f}x  {rate / ftz_best:>9.2f}x  {load:>7.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
