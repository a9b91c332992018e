"""One SAC update's time at a commit and at this checkout, in alternating rounds: what a change did to it.

    .venv/bin/python bench/bench_update_ab.py BEFORE [--rounds 8] [--updates 30] [--threads 2]

BEFORE is a commit; its tree is checked out in a temporary git worktree. Each arm is a fresh process that imports
its tree's pacman_ros and times one K=3 learner on HalfCheetahVel's sizes (pacman-train's defaults) with this
checkout's bench_update_compile.update_time: ms per update, best of 3 timings of ``--updates``. A VM's speed drifts
over minutes, so a round's two runs are a pair (their order alternates from round to round), and the figure is the
after/before ratio per round, its mean and 95 % t interval over the rounds, in float32 and bfloat16. Nothing here
is a pass or fail; docs/benchmarks.md keeps the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))

from bench_update_compile import update_time  # noqa: E402
from worktree import worktree_at  # noqa: E402


def arm(tree: Path, dtype: str, args: argparse.Namespace) -> dict[str, float]:
    """One measurement in a fresh process whose pacman_ros is ``tree``'s."""
    command = [sys.executable, __file__, "--one", dtype, "--updates", str(args.updates), "--threads", str(args.threads)]
    env = os.environ | {"PYTHONPATH": os.pathsep.join([str(tree), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run(command, cwd=tree, env=env, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("before", nargs="?", help="the commit to compare this checkout with")
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--updates", type=int, default=30, help="updates per timing")
    parser.add_argument("--threads", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--one", metavar="DTYPE", help=argparse.SUPPRESS)  # internal: one arm, this process
    args = parser.parse_args()
    if args.one:
        import pacman_ros

        print(json.dumps(update_time(args.one, args.threads, args.updates) | {"tree": pacman_ros.__file__}))
        return 0
    if not args.before:
        parser.error("BEFORE is required")
    from pacman_ros.experiments.statistics import mean_ci

    with worktree_at(args.before) as before:
        for dtype in ("float32", "bfloat16"):
            ratios = []
            for r in range(args.rounds):
                sides = [("before", before), ("after", REPO)]
                ms = {side: arm(tree, dtype, args)["ms"] for side, tree in (sides if r % 2 == 0 else sides[::-1])}
                ratios.append(ms["after"] / ms["before"])
                print(
                    f"{dtype} round {r + 1}: before {ms['before']:.2f} ms/update, after {ms['after']:.2f}, "
                    f"after/before {ratios[-1]:.3f} (load {os.getloadavg()[0]:.2f})",
                    flush=True,
                )
            ci = mean_ci(ratios)
            print(f"{dtype}: after/before {ci['mean']:.3f} +- {ci['ci95']:.3f} over {args.rounds} rounds", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
