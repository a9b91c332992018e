"""Does torch.compile pay for the SAC update on this CPU? One K=3 update (pacman-train's defaults: 256x256, batch
256), eager against the losses compiled with torch.compile (inductor), in float32 and bfloat16, in one process.

    .venv/bin/python bench/bench_update_compile.py [--threads 2] [--updates 100] [--rounds 3]

The two learners start alike (same seed, same replay buffer); the rounds alternate eager and compiled, so load
that comes and goes falls on both; each figure is the best round's ms per update. The compile's own time (the
first updates) is printed apart. Nothing here is a pass or fail; docs/benchmarks.md keeps the figures.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np
import torch

from pacman_ros.rl.sac import EnsembleSAC
from pacman_ros.rl.sac_config import SACConfig

K, OBS, ACT = 3, 17, 6  # HalfCheetahVel's sizes
WARM_UPDATES = 30


def learner(matmul_dtype: str, threads: int, compiled: bool, k: int = K, **settings: object) -> EnsembleSAC:
    """A K-member learner on HalfCheetahVel's sizes (other SACConfig ``settings`` given) with 5,000 random
    transitions in its buffer."""
    config = SACConfig(matmul_dtype=matmul_dtype, threads=threads, learning_starts=1000, **settings)  # type: ignore[arg-type]
    tasks = np.linspace(0.0, 3.0, 10).reshape(-1, 1)
    agent = EnsembleSAC(k, OBS, ACT, tasks, -np.ones(ACT), np.ones(ACT), config, capacity=20_000)
    rng = np.random.default_rng(0)
    for _ in range(5000):
        agent.observe(
            rng.normal(size=(k, OBS)),
            rng.normal(size=(k, OBS)),
            rng.uniform(-1, 1, (k, ACT)),
            rng.normal(size=k),
            np.zeros(k),
            rng.integers(0, len(tasks), k),
        )
    if compiled:
        agent._critic_loss = torch.compile(agent._critic_loss, dynamic=False)  # type: ignore[method-assign]
        agent._actor_loss = torch.compile(agent._actor_loss, dynamic=False)  # type: ignore[method-assign]
    return agent


def timed(agent: EnsembleSAC, updates: int) -> float:
    """Seconds per update over ``updates`` updates."""
    start = time.perf_counter()
    for _ in range(updates):
        agent.update()
    return (time.perf_counter() - start) / updates


def update_time(
    dtype: str, threads: int, updates: int = 50, rounds: int = 3, k: int = K, **settings: object
) -> dict[str, float]:
    """One fresh learner's update in this process: ms per update (best of ``rounds`` timings of ``updates``), minor
    page faults per update, and the load average after."""
    agent = learner(dtype, threads, compiled=False, k=k, **settings)
    timed(agent, 20)
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    best = min(timed(agent, updates) for _ in range(rounds))
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults
    return {"ms": 1e3 * best, "faults": faults / (rounds * updates), "load": os.getloadavg()[0]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--threads", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--updates", type=int, default=100, help="updates per round")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} threads, load {os.getloadavg()[0]:.1f}")
    for dtype in ("float32", "bfloat16"):
        agents = {mode: learner(dtype, args.threads, mode == "compiled") for mode in ("eager", "compiled")}
        for mode, agent in agents.items():
            first = timed(agent, WARM_UPDATES)
            print(f"{dtype} {mode}: first {WARM_UPDATES} updates (the compile included) {first:.3f} s each")
        best = {mode: float("inf") for mode in agents}
        for _ in range(args.rounds):
            for mode, agent in agents.items():
                best[mode] = min(best[mode], timed(agent, args.updates))
        ratio = best["eager"] / best["compiled"]
        print(
            f"{dtype}: eager {1e3 * best['eager']:.2f} ms/update, compiled {1e3 * best['compiled']:.2f} ms/update, "
            f"compiled/eager speed {ratio:.2f}x (load {os.getloadavg()[0]:.1f})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
