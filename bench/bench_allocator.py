"""What keeping freed pages mapped (SACConfig.retain_freed_memory, rl/allocator.py) saves per SAC update.

    .venv/bin/python bench/bench_allocator.py [--rounds 5] [--threads 2] [--updates 50]

One K=3 update on HalfCheetahVel's sizes (pacman-train's defaults: 256x256, batch 256), each arm in a fresh
process (malloc's settings are process-wide and cannot be undone), the arms alternating round by round so that
load that comes and goes falls on both. Each process prints its best of 3 timings of ``--updates`` updates and
the minor page faults per update. The figure: the retained/default time ratio per round, its mean and 95 % t
interval over the rounds, in float32 and bfloat16.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_update_compile import update_time  # noqa: E402

from pacman_ros.experiments.statistics import mean_ci  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--threads", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--updates", type=int, default=50, help="updates per timing")
    parser.add_argument("--one", nargs=2, metavar=("DTYPE", "RETAIN"), help=argparse.SUPPRESS)  # internal
    args = parser.parse_args()
    if args.one:
        print(json.dumps(update_time(args.one[0], args.threads, args.updates, retain_freed_memory=args.one[1] == "1")))
        return 0
    for dtype in ("float32", "bfloat16"):
        ratios = []
        for r in range(args.rounds):
            arms = {}
            for retain in (True, False):
                command = [sys.executable, __file__, "--one", dtype, str(int(retain)), "--threads", str(args.threads),
                           "--updates", str(args.updates)]  # fmt: skip
                done = subprocess.run(command, check=True, capture_output=True, text=True)
                arms[retain] = json.loads(done.stdout.splitlines()[-1])
            ratios.append(arms[True]["ms"] / arms[False]["ms"])
            on, off = arms[True], arms[False]
            print(
                f"{dtype} round {r + 1}: retained {on['ms']:.2f} ms/update ({on['faults']:.0f} faults), default "
                f"{off['ms']:.2f} ({off['faults']:.0f} faults), ratio {ratios[-1]:.3f} (load {off['load']:.2f})",
                flush=True,
            )
        ci = mean_ci(ratios)
        print(f"{dtype}: retained/default time {ci['mean']:.3f} +- {ci['ci95'] or 0:.3f} over {args.rounds} rounds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
