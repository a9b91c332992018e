"""pacman-eval: score a trained committee per task, the selector's member beside the best one (oracle).

    pacman-eval --committee committees/cheetah --split test --episodes 5
    pacman-eval --committee committees/cheetah --few-shot 3 --finetune-steps 5000 --json

Every member runs the same episodes on every task; "covered" says whether the task lies within
epsilon of some representative (the selector still picks the nearest member when it does not).
"""

from __future__ import annotations

import argparse
import json
import sys

from pacman_ros.committee.manifest import ManifestError
from pacman_ros.policy.checkpoint import CheckpointError
from pacman_ros.rl.evaluate import FewShotResult, TaskEvaluation, as_json, evaluate_committee, few_shot, summarize
from pacman_ros.rl.sac_config import finetune_learning_starts
from pacman_ros.tasks.family import SPLITS, DescriptorError
from pacman_ros.tools.args import positive_int
from pacman_ros.tools.sac_flags import add_sac_flags, default_threads, sac_config

SAC_FLAGS = ("threads", "device")  # of the learner that fine-tunes (--finetune-steps)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="pacman-eval",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("\n\n", 1)[1],
    )
    p.add_argument("--committee", required=True, help="committee directory (committee.yaml + member checkpoints)")
    p.add_argument("--split", choices=SPLITS, default="test", help="which tasks (default test)")
    p.add_argument(
        "--tasks",
        metavar="ID,ID",
        type=lambda t: [x for x in t.split(",") if x],
        help="evaluate these task ids instead of a split",
    )
    p.add_argument(
        "--episodes", type=positive_int, default=5, help="evaluation episodes per member and task (default 5)"
    )
    p.add_argument(
        "--few-shot",
        type=positive_int,
        metavar="N",
        help="few-shot mode: try every member N episodes per task, keep the best",
    )
    p.add_argument(
        "--finetune-steps",
        type=positive_int,
        metavar="M",
        help="with --few-shot: fine-tune the kept member M env steps on the task",
    )
    p.add_argument("--seed", type=int, default=0, help="episode reset seeds start here (default 0)")
    add_sac_flags(p, SAC_FLAGS, defaults={"threads": default_threads()})  # the fine-tuning learner's
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if args.finetune_steps and not args.few_shot:
        p.error("--finetune-steps needs --few-shot N")
    bar = None

    def start(total: int) -> None:
        """Show the bar once the committee loaded: a refusal before it prints on a line of its own."""
        nonlocal bar
        if not args.no_progress:
            from tqdm import tqdm

            bar = tqdm(desc="pacman-eval", unit="task", total=total, file=sys.stderr)

    def tick(_result: object) -> None:
        if bar is not None:
            bar.update(1)

    adapted: list[FewShotResult] = []
    evaluated: list[TaskEvaluation] = []
    try:
        if args.few_shot:
            config = None
            if args.finetune_steps:
                starts = finetune_learning_starts(args.finetune_steps)
                config = sac_config(p, args, SAC_FLAGS, seed=args.seed, learning_starts=starts)
            adapted = few_shot(
                args.committee,
                args.split,
                args.few_shot,
                args.finetune_steps or 0,
                args.episodes,
                args.seed,
                config,
                task_ids=args.tasks,
                on_task=tick,
                on_start=start,
            )
        else:
            evaluated = evaluate_committee(
                args.committee, args.split, args.episodes, args.seed, task_ids=args.tasks, on_task=tick, on_start=start
            )
    except (ManifestError, CheckpointError, DescriptorError) as err:
        p.exit(2, f"pacman-eval: error: {err}\n")
    finally:
        if bar is not None:
            bar.close()
    doc = {
        "committee": args.committee,
        "split": args.split,
        "episodes": args.episodes,
        "tasks": [as_json(r) for r in (adapted if args.few_shot else evaluated)],
    }
    if args.few_shot:
        doc |= {"few_shot": args.few_shot, "finetune_steps": args.finetune_steps or 0}
    else:
        doc["summary"] = summarize(evaluated)
    if args.json:
        print(json.dumps(doc))
    elif args.few_shot:
        _print_few_shot(adapted)
    else:
        _print_table(evaluated, doc["summary"])
    return 0


def _fmt(score) -> str:
    text = f"{score.mean_return:9.1f}"
    return text + (f" ({score.success_rate:4.0%})" if score.success_rate is not None else "")


def _print_table(results, summary: dict) -> None:
    velocity = bool(results) and results[0].selected_score.mean_velocity is not None  # the family commands one
    print(
        f"{'task':<24} {'split':<5} {'covered':<7} {'dist':>6}  "
        f"{'selector':>8} {'return':>9}  {'oracle':>6} {'return':>9}"
        + ("  velocity (selector, m/s)" if velocity else "")
    )
    for r in results:
        print(
            f"{r.task_id:<24} {r.split:<5} {'yes' if r.covered else 'NO':<7} {r.distance:6.3f}  "
            f"{r.selected:>8} {_fmt(r.selected_score)}  {r.oracle:>6} {_fmt(r.oracle_score)}"
            + (f"  {r.selected_score.mean_velocity:8.3f}" if velocity else "")
        )
    if summary["tasks"]:
        print(
            f"mean return: selector {summary['selector_return']:.1f}, oracle {summary['oracle_return']:.1f}; "
            f"covered {summary['covered']}/{summary['tasks']}; selector picked the oracle's member on "
            f"{summary['selector_is_oracle']:.0%} of tasks"
            + (f"; selector velocity {summary['selector_velocity']:.2f} m/s" if "selector_velocity" in summary else "")
        )


def _print_few_shot(results) -> None:
    print(f"{'task':<24} {'split':<5} {'member':>6} {'before':>9} {'after':>9}")
    for r in results:
        after = _fmt(r.after) if r.after is not None else "-"
        print(f"{r.task_id:<24} {r.split:<5} {r.chosen:>6} {_fmt(r.before)} {after:>9}")


if __name__ == "__main__":
    sys.exit(main())
