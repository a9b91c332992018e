"""pacman-train: cluster a family's training tasks and train one SAC member per cluster.

    pacman-train --family halfcheetah_vel --k 3 --epsilon 0.5 --method gia --steps 100000 --out committees/cheetah

--steps is per member: every member takes that many env steps, with one gradient step each. Running
again with the same settings and --out resumes from the checkpoints there (up to --steps in total).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from pacman_ros.committee import METHODS
from pacman_ros.committee.cover import NORMS
from pacman_ros.committee.manifest import ManifestError
from pacman_ros.policy.checkpoint import CheckpointError
from pacman_ros.rl.trainer import TrainingError, train_committee
from pacman_ros.tasks.family import DescriptorError
from pacman_ros.tools.args import positive_float, positive_int
from pacman_ros.tools.sac_flags import add_sac_flags, default_threads, sac_config

SAC_FLAGS = ("hidden", "batch_size", "learning_starts", "matmul_dtype", "critic_layer_norm", "project_params",
             "device", "threads")  # fmt: skip


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="pacman-train",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("\n\n", 1)[1],
    )
    p.add_argument("--family", required=True, help="task family (e.g. halfcheetah_vel)")
    p.add_argument("--k", type=positive_int, required=True, help="committee size")
    p.add_argument("--epsilon", type=positive_float, required=True, help="cover radius")
    p.add_argument("--method", choices=METHODS, default="gia", help="cover method (default gia)")
    p.add_argument("--norm", choices=NORMS, default="linf", help="cover distance (default linf)")
    p.add_argument("--steps", type=positive_int, required=True, help="env steps per member")
    p.add_argument("--out", required=True, help="committee directory to write (or resume)")
    p.add_argument("--seed", type=int, default=0, help="seed of the cover method, networks and envs (default 0)")
    p.add_argument(
        "--tasks",
        metavar="ID,ID",
        type=lambda t: [x for x in t.split(",") if x],
        help="train on these task ids of the family instead of its training split",
    )
    p.add_argument(
        "--ball-tasks",
        type=int,
        default=0,
        metavar="N",
        help="also train each member on N tasks spread over its epsilon-ball (continuous families; "
        "default 0: its cluster's tasks only)",
    )
    p.add_argument("--force", action="store_true", help="start afresh even if --out holds another committee")
    add_sac_flags(p, SAC_FLAGS, defaults={"threads": default_threads()})
    p.add_argument("--save-every", type=positive_int, default=None, help="checkpoint interval in steps per member")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    return p


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    config = sac_config(p, args, SAC_FLAGS, seed=args.seed)
    try:
        report = train_committee(
            args.family,
            args.k,
            args.epsilon,
            args.method,
            args.steps,
            args.out,
            norm=args.norm,
            config=config,
            save_every=args.save_every or 0,
            progress=not args.no_progress,
            force=args.force,
            task_ids=args.tasks,
            ball_tasks=args.ball_tasks,
        )
    except (TrainingError, ManifestError, CheckpointError, DescriptorError, ValueError) as err:
        p.exit(2, f"pacman-train: error: {err}\n")
    except KeyboardInterrupt:
        p.exit(130, f"pacman-train: interrupted; checkpoints saved in {args.out}, run again to resume\n")
    summary: dict[str, Any] = {
        "directory": str(report.directory),
        "family": report.manifest.family,
        "k": report.manifest.k,
        "coverage": report.manifest.coverage,
        "uncovered": report.uncovered,
        "steps_per_member": report.steps_per_member,
        "steps_this_run": report.steps_this_run,
        "env_steps_per_s": round(report.env_steps_per_s, 1),
        "members": [
            {
                "index": m.index,
                "tasks": len(m.tasks),
                "checkpoint": m.checkpoint,
                "recent_return": report.final_returns[m.index],
                "recent_success": report.final_success[m.index],
            }
            for m in report.manifest.members
        ],
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"{summary['directory']}: {summary['k']} members, coverage {summary['coverage']:.3f}, "
            f"{summary['steps_per_member']} steps per member ({summary['env_steps_per_s']} env steps/s this run)"
        )
        for m in summary["members"]:
            recent = "-" if m["recent_return"] is None else f"{m['recent_return']:.1f}"
            success = "" if m["recent_success"] is None else f", recent success {m['recent_success']:.0%}"
            print(f"  member {m['index']}: {m['tasks']} tasks, recent return {recent}{success}, {m['checkpoint']}")
        print("  uncovered: " + (", ".join(report.uncovered) if report.uncovered else "none"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
