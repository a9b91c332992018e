"""What projecting the task parameters saves: MT50 on the official Phi-3 embeddings (3072 numbers per task),
`pacman-train` with and without --project-params, measured in the same run.

    .venv/bin/python bench/bench_projection.py                 # K=3, 1,500 steps per member, 1 round
    .venv/bin/python bench/bench_projection.py --rounds 2 --threads 2

Both are the real command (a fresh process each: gradient cover K=3 at epsilon 0.8, as
experiments/metaworld_mt50*.yaml train, SAC 256x256, batch 256), timed from their own training_log.csv
over the steady state, every step also updating (bench_train.ours). Rounds alternate the two, so a change
in machine load hits both; the load average is printed beside every figure.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_train import ours  # noqa: E402

COVER = ("--family", "metaworld_mt50_phi3", "--epsilon", "0.8", "--method", "gradient")
EPISODE = 500  # Meta-World episode length


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--k", type=int, default=3, help="committee size (default 3)")
    p.add_argument("--steps", type=int, default=1500, help="env steps per member (default 1500)")
    p.add_argument("--learning-starts", type=int, default=100, help="warm-up steps (default 100)")
    p.add_argument("--threads", type=int, default=1, help="pacman-train --threads (default 1)")
    p.add_argument("--rounds", type=int, default=1, help="alternating rounds; the best of each is kept")
    args = p.parse_args(argv)
    print(f"metaworld_mt50_phi3 (3072-d task parameters), K={args.k}, {args.steps} steps per member, "
          f"learning starts {args.learning_starts}, --threads {args.threads}, {os.cpu_count()} cores")  # fmt: skip
    variants = {"full input": (), "--project-params": ("--project-params",)}
    best: dict[str, float] = {}
    for r in range(args.rounds):
        for name, extra in variants.items():
            load = os.getloadavg()[0]
            rate = ours(args.k, args.steps, args.learning_starts, args.threads, (*COVER, *extra), EPISODE)
            best[name] = max(best.get(name, 0.0), rate)
            print(f"round {r}  {name:<18} {rate:8.1f} env steps/s  (load 1m {max(load, os.getloadavg()[0]):.2f})",
                  flush=True)  # fmt: skip
    print(f"--project-params / full input: {best['--project-params'] / best['full input']:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
