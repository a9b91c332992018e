"""Issue 43's figures, offline half: what a member grown for a task outside the cover is worth, per budget.

Per case, a task that a cover of the shipped committee's representatives with a smaller epsilon leaves outside
every ball (the families refuse targets beyond their ranges, and the shipped epsilons cover the whole range): the
nearest member's mean return on the task, and the grown member's after each budget of fine-tuning steps, the two
scored on the same recorded episode seeds by the grow worker's own gate (pacman_ros/rl/grow.py). The candidate
trains as the grow worker trains it (grow_candidate: from the nearest member's checkpoint and training state, one
torch thread), in one run of the largest budget whose saves at the smaller budgets are kept and scored, so 5k,
20k and 50k cost 50k steps in all. The CPU seconds of the run up to each budget are recorded.

Resumable: a finished case is in the JSON, and a run started again continues a case from its last save (the
worker's resume: the replay buffer refills).

    OMP_NUM_THREADS=1 .venv/bin/python bench/bench_grow.py --out bench/results/grow_2026-12-24.json
    .venv/bin/python bench/bench_grow.py --out /tmp/grow.json --budgets 500,1000 --episodes 1 --cases cheetah_low
    .venv/bin/python bench/bench_grow.py --plot docs/images/grow.png bench/results/grow_*2026-12-24.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import torch

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pacman_ros.committee.directory import atomic_write, checkpoint_path, training_state_path  # noqa: E402
from pacman_ros.committee.manifest import load_manifest  # noqa: E402
from pacman_ros.rl.grow import gate, grow_candidate, start_progress  # noqa: E402
from pacman_ros.tasks.registry import get_family  # noqa: E402


@dataclass(frozen=True)
class Case:
    """A shipped committee, the smaller epsilon of the cover the task lies outside, and the task's target."""

    name: str
    committee: str  # relative to the repository
    epsilon: float
    target: float


CASES = (
    Case("cheetah_low", "committees/halfcheetah_vel", 0.25, 0.0),  # below the smallest representative (0.454)
    Case("cheetah_high", "committees/halfcheetah_vel", 0.25, 3.0),  # above the largest (2.502)
    Case("fwdback_backward", "committees/halfcheetah_fwdback", 0.5, -0.6),  # backward; nearest: the forward member
)


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor()


def run_case(case: Case, budgets: list[int], episodes: int, seed: int, scratch: Path) -> dict[str, Any]:
    """The nearest member's score on the case's task and the candidate's at each budget."""
    directory = REPO / case.committee
    manifest = load_manifest(directory)
    family = get_family(manifest.family)
    task = family.resolve(params=[case.target])
    choice = manifest.select(task.params)
    if choice.distance <= case.epsilon:
        raise SystemExit(f"{case.name}: {case.target} lies within {case.epsilon} of member {choice.member}")
    nearest = checkpoint_path(directory, manifest.members[choice.member])
    staging, kept = scratch / case.name, scratch / f"{case.name}.kept"
    kept.mkdir(parents=True, exist_ok=True)
    cpu_at: dict[int, float] = {}
    cpu0 = time.process_time()

    def keep(steps: int, total: int) -> None:
        """At a budget: the save copied aside (the next save replaces it), and the CPU seconds so far."""
        print(f"{case.name}: {steps}/{total} steps", file=sys.stderr, flush=True)
        if steps in budgets:
            source = staging / f"candidate_{steps}.safetensors"
            shutil.copyfile(source, kept / source.name)
            shutil.copyfile(training_state_path(source), training_state_path(kept / source.name))
            cpu_at[steps] = time.process_time() - cpu0

    progress = start_progress(staging, choice.member, task, budgets[-1], seed)
    save_every = min(budgets[0], *(b - a for a, b in zip(budgets, budgets[1:])))
    wall0 = time.monotonic()
    grow_candidate(nearest, family, task, staging, progress, save_every=save_every, threads=1, on_progress=keep)
    record: dict[str, Any] = {**asdict(case), "nearest": choice.member, "distance": choice.distance,
                              "resumed_from": progress.steps, "train_wall_s": round(time.monotonic() - wall0, 1),
                              "budgets": {}}  # fmt: skip
    for budget in budgets:
        result = gate(kept / f"candidate_{budget}.safetensors", nearest, family, task, episodes, seed, 0.0)
        record["incumbent"], record["seeds"] = result.incumbent, result.seeds
        record["budgets"][str(budget)] = {"candidate": result.candidate, "train_cpu_s": cpu_at.get(budget)}
        print(
            f"{case.name}: {budget} steps: grown {result.candidate:.1f}, member {choice.member} {result.incumbent:.1f}"
        )
    return record


def plot(out: Path, results: list[Path]) -> None:
    """One panel per case: the nearest member's return (dashed) and the grown member's after each budget."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = {name: c for path in results for name, c in json.loads(path.read_text())["cases"].items()}
    fig, axes = plt.subplots(1, len(cases), figsize=(4 * len(cases), 3.4), squeeze=False)
    for ax, case in zip(axes[0], cases.values()):
        steps = [int(b) for b in case["budgets"]]
        ax.plot(steps, [r["candidate"] for r in case["budgets"].values()], "o-", label="grown member")
        ax.axhline(case["incumbent"], color="grey", linestyle="--", label=f"nearest member ({case['nearest']})")
        ax.set_title(f"{case['committee'].split('/')[-1]}, target {case['target']:g} m/s", fontsize=9)
        ax.set_xlabel("fine-tuning env steps")
        ax.set_xlim(0, max(steps) * 1.05)
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel(f"mean return, {json.loads(results[0].read_text())['episodes']} episodes")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--plot", type=Path, help="draw the figure of the results JSONs given instead, and stop")
    p.add_argument("results", type=Path, nargs="*", help="with --plot: the results JSONs")
    p.add_argument("--out", type=Path, help="results JSON (created, or resumed)")
    p.add_argument("--budgets", default="5000,20000,50000", help="fine-tuning budgets, comma-separated")
    p.add_argument("--episodes", type=int, default=5, help="gate episodes per member and budget")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cases", default=",".join(c.name for c in CASES), help="which cases, comma-separated")
    args = p.parse_args()
    if args.plot:
        plot(args.plot, args.results)
        return 0
    if args.out is None:
        p.error("--out is required (or --plot)")
    torch.set_num_threads(1)
    budgets = sorted({int(b) for b in args.budgets.split(",")})
    doc = json.loads(args.out.read_text()) if args.out.exists() else {"cases": {}}
    doc["machine"] = {"cpu": cpu_model(), "torch": torch.__version__, "threads": 1, "load_1min": os.getloadavg()[0]}
    doc.update(budgets=budgets, episodes=args.episodes, seed=args.seed, command=" ".join(sys.argv))
    scratch = args.out.parent / f"{args.out.stem}.staging"  # candidates and saves: not for git
    wanted = args.cases.split(",")
    for case in CASES:
        if case.name in wanted and case.name not in doc["cases"]:
            doc["cases"][case.name] = run_case(case, budgets, args.episodes, args.seed, scratch)
            atomic_write(args.out, (json.dumps(doc, indent=1) + "\n").encode())
    for name, record in doc["cases"].items():
        row = ", ".join(f"{b} steps {r['candidate']:.1f}" for b, r in record["budgets"].items())
        print(f"{name}: target {record['target']}, member {record['nearest']} {record['incumbent']:.1f}; grown: {row}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
