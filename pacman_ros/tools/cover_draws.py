"""pacman-cover-draws: PACMAN's cover against KMeans++ and random representatives over many task draws (no RL).

    pacman-cover-draws --draws 200 --out experiments/runs/cover_draws
    pacman-cover-draws --draws 20 --families halfcheetah_fwdback --out out/draws

For each draw of training and held-out tasks: the fraction of held-out tasks within epsilon of a member, and for
forward/backward how often a held-out target goes to a member trained on the other direction. Writes
results.json, results.md and cover_draws.png into --out (docs/experiments.md). Exit 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pacman_ros.tools.args import positive_int


def parser() -> argparse.ArgumentParser:
    from pacman_ros.experiments.cover_draws import draw_families

    p = argparse.ArgumentParser(
        prog="pacman-cover-draws",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("\n\n", 1)[1],
    )
    p.add_argument("--draws", type=positive_int, default=200, help="task draws per family (default 200)")
    p.add_argument(
        "--families", nargs="+", choices=list(draw_families()), default=list(draw_families()), help="default: all"
    )
    p.add_argument("--out", required=True, help="directory for results.json, results.md and cover_draws.png")
    p.add_argument("--no-progress", action="store_true", help="no progress line")
    return p


def main(argv: list[str] | None = None) -> int:
    from pacman_ros.experiments.cover_draws import run_draws

    args = parser().parse_args(argv)
    files = run_draws(args.draws, args.families, Path(args.out), progress=not args.no_progress)
    print((Path(args.out) / "results.md").read_text())
    print("written: " + ", ".join(str(f) for f in files))
    return 0


if __name__ == "__main__":
    sys.exit(main())
