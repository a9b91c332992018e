"""One experiment against a baseline experiment: the same arms and seeds trained two ways (a learner change).

    baseline.md            per arm and seed present in both: each headline metric here, in the baseline, and
                           the difference; then the mean difference over the paired seeds
    baseline_curves.png    learning curves per paired arm: this experiment solid, the baseline dashed

The two must measure the same thing: the same family, cover norm, evaluation and few-shot stage, and every arm
they share the same method, K, epsilon and budget. What may differ is how members learn (the spec's sac
section), which the report names. Trials are paired by arm and seed; a trial of a shared arm finished in only
one of the two is left out (and listed).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from pacman_ros.committee.directory import atomic_write
from pacman_ros.experiments.report import (
    CURVE_BINS,
    binned_curve,
    longest_steps,
    metric_digits,
    save_figure,
    trial_metrics,
)
from pacman_ros.experiments.runner import SPEC_NAME, ExperimentError, finished_trials
from pacman_ros.experiments.spec import SCRATCH, ArmSpec, ExperimentSpec, spec_from_doc

SAME = ("family", "norm", "evaluation", "few_shot")  # spec fields two compared experiments must share


def load_baseline(spec: ExperimentSpec, baseline: Path) -> ExperimentSpec:
    """The baseline directory's recorded spec, if it measures what ``spec`` does (ExperimentError otherwise)."""
    path = baseline / SPEC_NAME
    try:
        held = spec_from_doc(json.loads(path.read_text()))
    except OSError:
        raise ExperimentError(f"{baseline}: not an experiment directory (no readable {SPEC_NAME})") from None
    except (KeyError, TypeError, ValueError) as err:
        raise ExperimentError(f"{path}: not a recorded experiment spec ({err})") from None
    mine, theirs = spec.to_doc(), held.to_doc()
    differs = [name for name in SAME if mine[name] != theirs[name]]
    if differs:
        raise ExperimentError(f"{baseline} measures something else: {', '.join(differs)} differ(s)")
    arms = {a.name: _arm_setup(held, a) for a in held.arms}
    for arm in spec.arms:
        if arms.get(arm.name, _arm_setup(spec, arm)) != _arm_setup(spec, arm):
            raise ExperimentError(
                f"{baseline}: arm {arm.name!r} is set up differently there (method, K, epsilon, steps)"
            )
    return held


def _arm_setup(spec: ExperimentSpec, arm: ArmSpec) -> tuple[Any, ...]:
    return arm.method, arm.k, arm.epsilon, spec.trial_steps(arm), arm.cpu_seconds, arm.cpu_seconds_of


def _learner_difference(spec: ExperimentSpec, held: ExperimentSpec) -> str:
    mine, theirs = spec.to_doc()["sac"], held.to_doc()["sac"]
    changed = [f"{k} {mine[k]!r} (baseline {theirs[k]!r})" for k in mine if mine[k] != theirs.get(k)]
    return ", ".join(changed) if changed else "none (the same learner settings)"


def write_baseline_report(
    spec: ExperimentSpec, out: Path, results: list[dict[str, Any]], held: ExperimentSpec, baseline: Path
) -> list[Path]:
    """baseline.md and baseline_curves.png in ``out`` from its finished trials' ``results``; returns the files
    written."""
    mine = {(r["arm"], r["seed"]): r for r in results}
    theirs = {(r["arm"], r["seed"]): r for r in finished_trials(held, baseline)[0]}
    paired = sorted(set(mine) & set(theirs))
    shared = {a.name for a in spec.arms} & {a.name for a in held.arms} | {SCRATCH}
    unpaired = sorted(p for p in set(mine) ^ set(theirs) if p[0] in shared)
    lines = [
        f"# {spec.family}: {out} against the baseline {baseline}",
        "",
        f"Learner change: {_learner_difference(spec, held)}. Each row: one arm and seed trained both ways, the same"
        " budget and evaluation; difference = this experiment minus the baseline (higher return is better).",
        "",
        "| arm | seed | metric | this | baseline | difference |",
        "|---|---|---|---|---|---|",
    ]
    differences: dict[tuple[str, str], list[float]] = {}
    for arm, seed in paired:
        a, b = trial_metrics(mine[arm, seed]), trial_metrics(theirs[arm, seed])
        for name in sorted(set(a) & set(b)):
            differences.setdefault((arm, name), []).append(a[name] - b[name])
            d = metric_digits(name)
            cells = f"{a[name]:.{d}f} | {b[name]:.{d}f} | {a[name] - b[name]:+.{d}f}"
            lines.append(f"| {arm} | {seed} | {name} | {cells} |")
    if differences:
        lines += ["", "Mean difference over the paired seeds:", "", "| arm | metric | seeds | mean difference |"]
        lines.append("|---|---|---|---|")
        for (arm, name), ds in sorted(differences.items()):
            lines.append(f"| {arm} | {name} | {len(ds)} | {np.mean(ds):+.{metric_digits(name)}f} |")
    if unpaired:
        lines += ["", "Finished in only one of the two (left out): " + ", ".join(f"{a}-seed{s}" for a, s in unpaired)]
    atomic_write(out / "baseline.md", ("\n".join(lines) + "\n").encode())
    return [out / "baseline.md", _curves(spec, out, [(mine[p], theirs[p]) for p in paired if p[0] != SCRATCH])]


def _curves(spec: ExperimentSpec, out: Path, pairs: list[tuple[dict[str, Any], dict[str, Any]]]) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    longest = longest_steps(spec, [r for pair in pairs for r in pair])
    x = (np.arange(CURVE_BINS) + 0.5) * longest / CURVE_BINS
    for i, (a, b) in enumerate(pairs):
        colour = f"C{i % 10}"
        label = f"{a['arm']} seed {a['seed']}"
        ax.plot(x, binned_curve(a["curve"], longest), color=colour, label=f"{label}: this")
        ax.plot(x, binned_curve(b["curve"], longest), color=colour, linestyle="--", label=f"{label}: baseline")
    ax.set_xlabel("env steps (all members)")
    ax.set_ylabel("training episode return")
    ax.set_title(f"{spec.family}: this experiment (solid) against the baseline (dashed)")
    if pairs:
        ax.legend(fontsize=7)
    return save_figure(fig, out / "baseline_curves.png")
