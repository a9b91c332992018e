"""pacman-train throughput as users run it, against the CleanRL-style reference, measured in the same run.

    .venv/bin/python bench/bench_train.py                  # K=3 HalfCheetahVel, 4,600 steps per member
    .venv/bin/python bench/bench_train.py --steps 2600     # shorter
    .venv/bin/python bench/bench_train.py --rounds 3       # each run 3 times: the ratios get an interval

Ours: the real `pacman-train` command (a fresh process, its defaults, --learning-starts 1000), timed from
its own training_log.csv: env steps of all members per second between the first episode that ends after
the warm-up and the last one (steady state, every step also updating). The reference: bench/cleanrl_sac.py
(one env, 256x256, batch 256) at 1 and 2 torch threads, each in a fresh process, timed over the same
steady-state window; the baseline is its best thread count. The load average is printed beside each figure.
With ``--rounds N`` every run is repeated N times, the order reversed every other round (a VM's speed drifts
over minutes), and each arm's ratio to that round's best reference gets its mean and 95 % t interval.

Then the update's arithmetic: its GFLOP, the sum of its matmuls' (``update_matmuls``), and the GFLOP/s reached
over the training loop (updates per second: env steps/s / K for pacman-train, env steps/s for the reference) and
by the update alone (``bench_update_compile.update_time``, in this process), beside the rate of the update's own
matmuls run bare on the same threads in this run (``matmul_rate``: each shape in its dtype) and of the widest
layer's shape alone (``widest_rate``), in float32 and, where the CPU has native bf16 (avx512_bf16 or amx_bf16),
for ``--matmul-dtype bfloat16`` too.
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
from typing import NamedTuple

from bench_update_compile import update_time

from pacman_ros.committee.directory import LOG_NAME
from pacman_ros.sim.env import make_env
from pacman_ros.tasks.registry import get_family

REPO = Path(__file__).resolve().parents[1]
EPISODE = 200  # HalfCheetahVel episode length: the log has one row per member every 200 steps
BATCH, HIDDEN = 256, (256, 256)  # pacman-train's defaults and the reference's


class Matmul(NamedTuple):
    """One batched product of an update: (members, m, k) x (members, k, n), ``count`` times, in ``dtype``."""

    count: int
    members: int
    m: int
    k: int
    n: int
    dtype: str

    @property
    def gflop(self) -> float:
        return 2.0 * self.count * self.members * self.m * self.k * self.n / 1e9


def update_matmuls(
    k: int, obs: int, param: int, act: int, dtype: str = "float32", batch: int = BATCH, hidden: Sequence[int] = HIDDEN
) -> list[Matmul]:
    """Every batched matmul of one SAC update of K members, as EnsembleSAC.update runs it (networks.py: one
    baddbmm per layer, the output layer in float32, the others in ``dtype``). The critic loss: the actor forward on
    the next states, the target critics forward, the critics forward and backward (weights' gradients, and the
    inputs' below the first layer). The actor loss: the actor forward and backward, the frozen critics forward and
    backward to their input (no weights' gradients). Elementwise work, the temperature and the target's lerp are
    left out."""

    def layers(members: int, sizes: Sequence[int], forwards: int, weight_grads: int, input_grads: int,
               first_input_grads: int) -> list[Matmul]:  # fmt: skip
        out = []
        for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=False)):
            kind = "float32" if i == len(sizes) - 2 else dtype
            out += [Matmul(forwards, members, batch, a, b, kind), Matmul(weight_grads, members, a, batch, b, kind),
                    Matmul(first_input_grads if i == 0 else input_grads, members, batch, b, a, kind)]  # fmt: skip
        return [m for m in out if m.count]

    actor, critic = (obs + param, *hidden, 2 * act), (obs + param + act, *hidden, 1)
    # the actor: forward on the next states and on the states, backward once; its input needs no gradient.
    # the critics: forward as the target, the critic and the actor's frozen view; backward to the weights once (the
    # critic loss), to the inputs twice, of which only the actor loss's reaches the first layer's input (the action)
    return [*layers(k, actor, 2, 1, 1, 0), *layers(2 * k, critic, 3, 1, 2, 1)]


def update_gflop(k: int, obs: int, param: int, act: int) -> float:
    """GFLOP of one SAC update of K members (2 per multiply-add): its matmuls' (update_matmuls)."""
    return sum(m.gflop for m in update_matmuls(k, obs, param, act))


def matmul_rate(matmuls: Sequence[Matmul], threads: int, seconds: float = 0.5) -> float:
    """GFLOP/s of the update's own matmuls run back to back as bare torch.baddbmm calls on ``threads`` threads:
    each shape timed in its dtype, the rate their FLOP sum over their time sum. What the update reaches if all
    else in it took no time."""
    import torch

    torch.set_num_threads(threads)
    kinds = {"float32": torch.float32, "bfloat16": torch.bfloat16}
    total = 0.0
    for mm in matmuls:
        kind = kinds[mm.dtype]
        x, w = torch.randn(mm.members, mm.m, mm.k, dtype=kind), torch.randn(mm.members, mm.k, mm.n, dtype=kind)
        b = torch.randn(mm.members, 1, mm.n, dtype=kind)
        for _ in range(5):
            torch.baddbmm(b, x, w)
        calls, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds / len(matmuls):
            torch.baddbmm(b, x, w)
            calls += 1
        total += mm.count * (time.perf_counter() - start) / calls
    return sum(m.gflop for m in matmuls) / total


def widest_rate(k: int, dtype: str, threads: int, seconds: float = 1.0) -> float:
    """GFLOP/s of torch.baddbmm on the hidden layer's shape alone, (2K, batch, 256) x (2K, 256, 256): the fastest
    of the update's shapes, the figure docs/benchmarks.md quoted before 2026-12-25."""
    width = HIDDEN[-1]
    return matmul_rate([Matmul(1, 2 * k, BATCH, width, width, dtype)], threads, seconds)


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
    p.add_argument("--rounds", type=int, default=1, help="repeat every run, the order alternating (default 1)")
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
    names = ["reference t=1", "reference t=2", *trains]
    results: dict[str, list[float]] = {name: [] for name in names}
    ratios: dict[str, list[float]] = {name: [] for name in trains}
    for round_ in range(args.rounds):
        for name in names if round_ % 2 == 0 else names[::-1]:  # the order alternates: a drift falls on both
            load = os.getloadavg()[0]
            if name.startswith("reference"):
                command = [sys.executable, __file__, "--reference", name[-1], "--steps", str(args.steps),
                           "--learning-starts", str(args.learning_starts)]  # fmt: skip
                done = subprocess.run(command, check=True, capture_output=True, text=True, cwd=REPO)
                rate = float(json.loads(done.stdout.splitlines()[-1])["rate"])
            else:
                extra = ("--matmul-dtype", trains[name])
                rate = ours(args.k, args.steps, args.learning_starts, args.threads, extra=extra)
            results[name].append(rate)
            load = max(load, os.getloadavg()[0])
            print(f"round {round_ + 1}: {name:<40} {rate:8.1f} env steps/s  (load 1m {load:.2f})", flush=True)
        round_best = max(results["reference t=1"][-1], results["reference t=2"][-1])
        for name in trains:
            ratios[name].append(results[name][-1] / round_best)
    if args.rounds > 1:
        from pacman_ros.experiments.statistics import mean_ci

        print(f"\nagainst each round's best reference, mean and 95 % t interval over {args.rounds} rounds:")
        for name, values in ratios.items():
            ci = mean_ci(values)
            print(f"  {name}: {ci['mean']:.2f} +- {ci['ci95']:.2f}x  ({', '.join(f'{v:.2f}' for v in values)})")
    mean = {name: sum(v) / len(v) for name, v in results.items()}
    best_threads = max((1, 2), key=lambda t: mean[f"reference t={t}"])
    best = mean[f"reference t={best_threads}"]
    family = get_family("halfcheetah_vel")
    env = make_env(family)
    dims = (env.observation_space.shape[0], family.param_dim, env.action_space.shape[0])
    env.close()
    ours_gflop, reference_gflop = update_gflop(args.k, *dims), update_gflop(1, dims[0], 0, dims[2])
    print(f"\none update: {ours_gflop:.2f} GFLOP for K={args.k}, {reference_gflop:.3f} for the reference (its matmuls)")
    print(f"reference at t={best_threads}: {best * reference_gflop:.1f} GFLOP/s achieved over its loop")
    for name, dtype in trains.items():
        floor = matmul_rate(update_matmuls(args.k, *dims, dtype=dtype), args.threads)
        widest = widest_rate(args.k, dtype, args.threads)
        alone = ours_gflop / (update_time(dtype, args.threads, 60, k=args.k)["ms"] / 1e3)
        loop = mean[name] / args.k * ours_gflop
        print(
            f"{name}: {mean[name] / best:.2f}x the best reference (mean rates over the rounds)\n"
            f"  {loop:.1f} GFLOP/s over the training loop, {alone:.1f} in the update alone; its own matmuls run bare "
            f"at {floor:.1f} ({100 * loop / floor:.0f} % and {100 * alone / floor:.0f} % of it); the widest layer's "
            f"shape alone at {widest:.1f} ({100 * loop / widest:.0f} % and {100 * alone / widest:.0f} %)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
