"""An experiment's results: results.json (every number per task, trial and seed), results.md (the seed as the
unit: per-arm means over seeds, arm-against-arm per-seed differences, IQM and probability of improvement;
statistics.py) and the plots a person looks at first.

    learning_curves.png     return against env steps (all members together) per arm, CI band over seeds;
                            beside it the second half of the budget on the means' own scale
    per_task_<split>.png    the selector's return per task and arm (bars, CI whiskers), the oracle's as dots
    velocity_<split>.png    the selected member's velocity per task and arm, where the family commands one
                            (HalfCheetah's forward velocity, Humanoid's velocity along its direction)
    success_<split>.png     the selector's success rate per task and arm, where the family has one (Meta-World)
    few_shot.png            return against fine-tuning steps on the few-shot tasks: each arm's best member
                            fine-tuned, the single arm's policy fine-tuned, SAC from scratch
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pacman_ros.committee import KMEANS
from pacman_ros.committee.directory import atomic_write
from pacman_ros.experiments.spec import SCRATCH, SINGLE, ArmSpec, ExperimentSpec
from pacman_ros.experiments.statistics import improvement_interval, iqm_interval, mean_ci, seed_difference

CURVE_BINS = 20  # learning curves: episode returns averaged within this many slices of the budget


def _by_arm(results: list[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    arms: dict[str, list[dict[str, Any]]] = {}
    for r in sorted(results, key=lambda r: r["seed"]):
        arms.setdefault(r["arm"], []).append(r)
    return arms


def _mean(xs: list[float]) -> float:
    return float(np.mean(xs))


def trial_metrics(result: dict[str, Any]) -> dict[str, float]:
    """One trial's headline numbers (each a mean over tasks): what results.md averages over seeds."""
    out: dict[str, float] = {}
    for split, block in result.get("zero_shot", {}).items():
        for key in ("selector_return", "oracle_return", "selector_success", "oracle_success", "selector_velocity"):
            if block["summary"].get(key) is not None:
                out[f"{split}.{key}"] = block["summary"][key]
    for steps, rows in result.get("few_shot", {}).items():
        if result["arm"] == SCRATCH:
            out[f"few_shot.after_{steps}"] = _mean([r["after"]["mean_return"] for r in rows])
            continue
        out["few_shot.before"] = _mean([r["before"]["mean_return"] for r in rows])
        out[f"few_shot.after_{steps}"] = _mean([r["after"]["mean_return"] for r in rows])
    return out


def summarize_experiment(results: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, Any]]]:
    """Per arm and metric: mean and 95 % CI over seeds."""
    summary: dict[str, dict[str, dict[str, Any]]] = {}
    for arm, trials in _by_arm(results).items():
        per_trial = [trial_metrics(r) for r in trials]
        names = sorted({n for m in per_trial for n in m})
        summary[arm] = {n: mean_ci([m[n] for m in per_trial if n in m]) for n in names}
    return summary


def write_report(
    spec: ExperimentSpec,
    out: Path,
    results: list[dict[str, Any]],
    missing: Sequence[str] = (),
    retired: Sequence[dict[str, Any]] = (),
) -> list[Path]:
    """results.json, results.md and the plots of the finished trials; ``missing`` names the unfinished ones,
    ``retired`` holds finished trials of arms the spec no longer has (runner.retired_trials): listed per trial
    and weighed by the pick of the trial to ship, compared with nothing. Returns the files written."""
    summary = summarize_experiment(results)
    compared, iqms, pick = comparisons(spec, results), iqm_table(results), training_pick([*results, *retired])
    doc = {
        "spec": spec.to_doc(),
        "summary": summary,
        "comparisons": compared,
        "iqm": iqms,
        "training_pick": pick,
        "trials": results,
        "missing": list(missing),
        "retired": [f"{r['arm']}-seed{r['seed']}" for r in retired],  # names only: each has its own result.json
    }
    # Compact: the trials' per-task records make up most of it. Indented, forward/backward's would pass the 2 MB
    # a tracked file may have at about 28 trials (73 KB each). Each trial's own result.json stays indented.
    atomic_write(out / "results.json", json.dumps(doc, separators=(",", ":"), allow_nan=False).encode())
    markdown = (
        _markdown(spec, summary, missing)
        + _comparison_markdown(compared)
        + _iqm_markdown(iqms)
        + _paired_markdown(spec, results)
        + _pick_markdown(pick)
        + _per_trial_markdown(results, retired)
    )
    atomic_write(out / "results.md", markdown.encode())
    plots = _plots(spec, out, results) if results else []  # nothing finished: nothing to draw
    return [out / "results.json", out / "results.md", *plots]


def _fmt(cell: dict[str, Any] | None, digits: int = 1) -> str:
    if cell is None or cell["mean"] is None:
        return "-"
    ci = "" if cell["ci95"] is None else f" ± {cell['ci95']:.{digits}f}"
    return f"{cell['mean']:.{digits}f}{ci} (n={cell['n']})"


def metric_digits(metric: str) -> int:
    """Success rates lie in [0, 1]: one decimal would round 0.35 and 0.44 alike."""
    return 3 if "success" in metric else 1


def _markdown(spec: ExperimentSpec, summary: dict[str, dict[str, dict[str, Any]]], missing: Sequence[str]) -> str:
    names = sorted({n for arm in summary.values() for n in arm}, key=lambda n: (n.split(".")[0], n))
    lines = [
        f"# {spec.family}: {', '.join(a.name for a in spec.arms)}",
        "",
        f"{len(spec.seeds)} seed(s) {list(spec.seeds)}, {spec.steps} env steps per trial (all members together)"
        f"{_own_budgets(spec)}. "
        "The unit is the seed: each trial's score is its mean over the tasks, and each cell the mean of those over "
        "seeds ± the half-width of the 95 % confidence interval (Student t), n = seeds. "
        "Zero-shot: `selector` is the member the cover picks, `oracle` the best member per task. Few-shot: "
        "`before` is the best member after the trial episodes, `after_M` the same member fine-tuned M steps; "
        f"in the `{SCRATCH}` row, SAC trained from scratch for M steps on each task.",
        "",
        "| arm | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for arm, cells in summary.items():
        lines.append(f"| {arm} | " + " | ".join(_fmt(cells.get(n), metric_digits(n)) for n in names) + " |")
    if missing:
        lines += ["", f"Not finished yet ({len(missing)}): {', '.join(missing)}. The same command runs them."]
    return "\n".join(lines) + "\n"


def _task_scores(block: dict[str, Any]) -> tuple[str, dict[str, float]]:
    """A split's selector score per task: success rate where the family has one, return otherwise."""
    scores = {row["task_id"]: row["selected_score"] for row in block["tasks"]}
    metric = "success_rate" if all(s.get("success_rate") is not None for s in scores.values()) else "mean_return"
    return metric, {task: s[metric] for task, s in scores.items()}


def _training_time(result: dict[str, Any]) -> str:
    """The last attempt's training seconds, and the member step it resumed from when it did not start at 0: what
    an equal wall-clock comparison is checked against."""
    seconds = result.get("train_seconds_this_attempt")
    if seconds is None:
        return "-"
    attempts = result.get("attempts") or [{}]
    start = int(attempts[-1].get("start_step", 0))
    return f"{seconds:,.0f} s" + (f" (resumed at member step {start:,})" if start else "")


def _cpu(machine: dict[str, Any]) -> str:
    """The CPU model and, where the trial recorded them, its flags that change matmul speed (trial.MATMUL_FLAGS:
    'none' where it has none of them); a trial from before the flags were recorded shows the model alone."""
    model = str(machine.get("cpu_model", "-"))
    if "cpu_flags" not in machine:
        return model
    return f"{model} ({', '.join(machine['cpu_flags']) or 'none'})"


def _compute(result: dict[str, Any]) -> str:
    """What a trial trained with: env steps, CPU seconds (and the budget's source), matmul dtype and threads,
    the CPU and the load beside it; '-' for what a trial from before these records does not have."""
    machine, load = result.get("machine") or {}, result.get("load_1min")
    cells = [
        f"{result['env_steps']:,}" if result.get("env_steps") is not None else "-",
        f"{result['cpu_seconds']:,.0f}" if result.get("cpu_seconds") is not None else "-",
        f"{machine.get('matmul_dtype', '-')}, {machine.get('threads', '-')} thread(s)" if machine else "-",
        _cpu(machine),
        f"{load['min']:.1f}-{load['max']:.1f} (mean {load['mean']:.1f})" if load else "-",
    ]
    return " | ".join(cells)


def _per_trial_markdown(results: list[dict[str, Any]], retired: Sequence[dict[str, Any]] = ()) -> str:
    """Each trial's selector score per split with a 95 % CI over its tasks (the spread a single seed shows), what
    it trained with, and its training time; a trial of a retired arm is marked so."""
    rows = []
    marked = [(r, "") for r in results] + [(r, " (retired arm)") for r in retired]
    for r, mark in sorted(marked, key=lambda x: (x[0]["seed"], x[0]["arm"])):
        cells = []
        for split, block in r.get("zero_shot", {}).items():
            metric, scores = _task_scores(block)
            cells.append(f"{split} {metric} {_fmt(mean_ci(list(scores.values())), metric_digits(metric))}")
        if cells:
            rows.append(
                f"| {r['arm']}-seed{r['seed']}{mark} | "
                + "; ".join(cells)
                + f" | {_compute(r)} | {_training_time(r)} |"
            )
    if not rows:
        return ""
    head = ["", "Per trial, the selector's score: mean over tasks ± 95 % CI over tasks, n = tasks (the spread within "
            "one seed, not between seeds); env steps (all members), CPU seconds of the training process, the matmul "
            "dtype it used and its torch threads, the CPU (with its matmul flags, where recorded) and the 1-minute "
            "load beside it ('-': a trial from before these were recorded, when matmul_dtype auto picked bfloat16 on "
            "CPUs with native bf16); and the training wall time of the trial's last start.", "",
            "| trial | zero-shot | env steps | CPU s | matmul | CPU | load | training time |",
            "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    return "\n".join(head + rows) + "\n"


def _seed_scores(results: list[dict[str, Any]], arm: str, split: str) -> dict[int, dict[str, float]]:
    """Per seed, the arm's selector score per task on ``split`` (success rate where the family has one)."""
    return {r["seed"]: _task_scores(r["zero_shot"][split])[1] for r in results if r["arm"] == arm
            and split in r.get("zero_shot", {})}  # fmt: skip


def _matrix(per_seed: dict[int, dict[str, float]], tasks: list[str]) -> np.ndarray:
    return np.array([[per_seed[s][t] for t in tasks] for s in sorted(per_seed)])


def comparisons(spec: ExperimentSpec, results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Each arm against its reference arms (_paired_arms), per split, the seed as the unit: the per-seed
    differences of task means with a t interval, and the probability of improvement over the seed x task
    scores (stratified bootstrap interval)."""
    rows = []
    splits = sorted({s for r in results for s in r.get("zero_shot", {})})
    for arm, reference in _paired_arms(spec):
        for split in splits:
            mine, theirs = _seed_scores(results, arm, split), _seed_scores(results, reference, split)
            if not (set(mine) & set(theirs)):
                continue
            metric = _task_scores(next(r for r in results if r["arm"] == arm)["zero_shot"][split])[0]
            tasks = sorted(set.intersection(*(set(v) for v in [*mine.values(), *theirs.values()])))
            means = [{s: float(np.mean([v[t] for t in tasks])) for s, v in d.items()} for d in (mine, theirs)]
            row = {"arm": arm, "against": reference, "split": split, "metric": metric, "tasks": len(tasks)}
            row |= seed_difference(*means)
            row["probability_of_improvement"] = improvement_interval(_matrix(mine, tasks), _matrix(theirs, tasks))
            rows.append(row)
    return rows


def iqm_table(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per arm and split: the IQM of the seed x task selector scores with its stratified bootstrap interval."""
    rows = []
    for arm in _by_arm(results):
        for split in sorted({s for r in results if r["arm"] == arm for s in r.get("zero_shot", {})}):
            per_seed = _seed_scores(results, arm, split)
            tasks = sorted(set.intersection(*(set(v) for v in per_seed.values())))
            metric = _task_scores(next(r for r in results if r["arm"] == arm)["zero_shot"][split])[0]
            rows.append({"arm": arm, "split": split, "metric": metric} | iqm_interval(_matrix(per_seed, tasks)))
    return rows


def training_pick(results: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The trial a committee is shipped from: the best selector score on the training targets (success rate
    where the family has one), never the held-out one, so the held-out score stays an honest estimate."""
    scored = []
    for r in results:
        if "train" in r.get("zero_shot", {}):
            metric, scores = _task_scores(r["zero_shot"]["train"])
            scored.append((float(np.mean(list(scores.values()))), metric, r))
    if not scored:
        return None
    score, metric, best = max(scored, key=lambda x: x[0])
    held_out = best["zero_shot"].get("test")
    return {"trial": f"{best['arm']}-seed{best['seed']}", "metric": metric, "train": score,
            "test": None if held_out is None else float(np.mean(list(_task_scores(held_out)[1].values())))}  # fmt: skip


def _pick_markdown(pick: dict[str, Any] | None) -> str:
    if pick is None:
        return ""
    d = metric_digits(pick["metric"])
    test = "" if pick["test"] is None else f"; its held-out {pick['metric']} {pick['test']:.{d}f}, not used to pick it"
    return (
        f"\nThe trial to ship a committee from, picked on the training targets alone: {pick['trial']} "
        f"(training-target {pick['metric']} {pick['train']:.{d}f}{test}).\n"
    )


def _comparison_markdown(rows: list[dict[str, Any]]) -> str:
    if not rows:
        return ""
    lines = [
        "",
        "Arm against arm, the seed as the unit: at each seed both finished, the arm's mean over the tasks minus the "
        "reference's; mean of those differences ± 95 % t interval over the seeds (n = seeds; above 0: the arm is "
        "ahead). 'no difference detected at N seeds' where the interval holds 0. P(arm > reference): the "
        "probability that a seed of the arm scores above a seed of the reference on a task, averaged over tasks, "
        "with a 95 % stratified bootstrap interval (rliable's probability of improvement). Every arm is set against "
        "the single policy, every cover arm against KMeans++ on the same K, epsilon and budget.",
        "",
        "| arm | against | metric | seeds | per-seed differences | difference | seed level | P(arm > reference) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        d = metric_digits(r["metric"])
        diffs = ", ".join(f"{x:+.{d}f}" for x in r["differences"])
        p = r["probability_of_improvement"]
        lines.append(
            f"| {r['arm']} | {r['against']} | {r['split']} {r['metric']} | {r['seeds']} | {diffs} | {_fmt(r, d)} | "
            f"{r['verdict']} | {p['p']:.2f} [{p['low']:.2f}, {p['high']:.2f}] |"
        )
    return "\n".join(lines) + "\n"


def _iqm_markdown(rows: list[dict[str, Any]]) -> str:
    if not rows:
        return ""
    lines = [
        "",
        "Interquartile mean (IQM) of each arm's selector scores over its seed x task matrix, with a 95 % "
        "stratified bootstrap interval (seeds resampled within each task; rliable's aggregate).",
        "",
        "| arm | metric | seeds | IQM [95 % CI] |",
        "|---|---|---|---|",
    ]
    for r in rows:
        d = metric_digits(r["metric"])
        lines.append(
            f"| {r['arm']} | {r['split']} {r['metric']} | {r['seeds']} | "
            f"{r['iqm']:.{d}f} [{r['low']:.{d}f}, {r['high']:.{d}f}] |"
        )
    return "\n".join(lines) + "\n"


def _paired_arms(spec: ExperimentSpec) -> list[tuple[str, str]]:
    """(arm, reference) pairs to compare task by task: every arm against the single policy, and every cover arm
    against the KMeans++ arm of the same K, epsilon and budget (the seed's comparison of covers)."""
    single = next((a.name for a in spec.arms if a.method == SINGLE), None)
    pairs = [(a.name, single) for a in spec.arms if single is not None and a.name != single]

    def settings(a: ArmSpec) -> tuple[Any, ...]:
        return a.k, a.epsilon, spec.trial_steps(a), a.cpu_seconds, a.cpu_seconds_of

    for arm in spec.arms:
        if arm.method not in (SINGLE, KMEANS):
            pairs += [(arm.name, b.name) for b in spec.arms if b.method == KMEANS and settings(b) == settings(arm)]
    return pairs


def _paired_markdown(spec: ExperimentSpec, results: list[dict[str, Any]]) -> str:
    """Each arm against a reference arm task by task: its selector score minus the reference's on the same task
    and seed, pooled over the seeds both finished. Pairing by task takes out how much the tasks differ, which
    the means over seeds above keep in, so it can tell apart arms those cannot."""
    trials = {(r["arm"], r["seed"]): r for r in results if r.get("zero_shot")}
    rows = []
    for arm, reference in _paired_arms(spec):
        seeds = sorted(seed for name, seed in trials if name == arm and (reference, seed) in trials)
        if not seeds:
            continue
        for split in trials[(arm, seeds[0])]["zero_shot"]:
            diffs = []
            for seed in seeds:
                metric, mine = _task_scores(trials[(arm, seed)]["zero_shot"][split])
                _, theirs = _task_scores(trials[(reference, seed)]["zero_shot"][split])
                diffs += [mine[task] - theirs[task] for task in mine if task in theirs]
            cell = _fmt(mean_ci(diffs), metric_digits(metric))
            ahead = sum(d > 0 for d in diffs)
            rows.append(f"| {arm} | {reference} | {split} {metric} | {seeds} | {cell} | {ahead} of {len(diffs)} |")
    if not rows:
        return ""
    caption = (
        "Task by task, pooled (a description, not a test): the arm's selector score minus the reference arm's on "
        "the same task and seed, pooled over the seeds both finished; mean ± 95 % CI, n = task-seed pairs. The "
        "tasks of one seed share one set of trained networks, so these pairs are not independent and the interval "
        "is too narrow to judge an arm by: the seed-level table above does that."
    )
    head = [
        "",
        caption,
        "",
        "| arm | against | metric | seeds | difference | pairs the arm is ahead on |",
        "|---|---|---|---|---|---|",
    ]
    return "\n".join(head + rows) + "\n"


def _own_budgets(spec: ExperimentSpec) -> str:
    """The arms trained on a budget of their own, as a clause of the table's caption."""
    own = [f"{a.name} {a.steps}" for a in spec.arms if a.steps is not None]
    own += [f"{a.name} {a.cpu_seconds:,.0f} CPU s" for a in spec.arms if a.cpu_seconds is not None]
    own += [f"{a.name} the CPU seconds of {a.cpu_seconds_of} at the same seed" for a in spec.arms if a.cpu_seconds_of]
    return f" ({', '.join(own)})" if own else ""


def longest_steps(spec: ExperimentSpec, results: list[dict[str, Any]]) -> int:
    """The x axis of the learning curves: the largest step budget, or the most steps a CPU-budget trial took."""
    budgets = [spec.trial_steps(a) for a in spec.arms if not a.cpu_budget]
    taken = [int(r["env_steps"]) for r in results if r.get("env_steps") is not None]
    return max(budgets + taken + [1])


def binned_curve(curve: list[list[float]], budget: int) -> np.ndarray:
    """Mean episode return within each of CURVE_BINS slices of the budget (NaN where none ended)."""
    out = np.full(CURVE_BINS, np.nan)
    if not curve:
        return out
    steps, returns = np.array(curve).T
    index = np.minimum((steps / budget * CURVE_BINS).astype(int), CURVE_BINS - 1)
    for b in range(CURVE_BINS):
        if (index == b).any():
            out[b] = returns[index == b].mean()
    return out


def _band(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean over seeds (rows) and the CI half-width per column, ignoring NaNs."""
    from scipy.stats import t

    n = np.sum(~np.isnan(rows), axis=0)
    with warnings.catch_warnings():  # a column without any value (no episode ended there) stays NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(rows, axis=0)
        sd = np.nanstd(rows, axis=0, ddof=1)
    half = np.where(n > 1, t.ppf(0.975, np.maximum(n - 1, 1)) * sd / np.sqrt(np.maximum(n, 1)), 0.0)
    return mean, np.nan_to_num(half)


def _plots(spec: ExperimentSpec, out: Path, results: list[dict[str, Any]]) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    arms = _by_arm(results)
    written = []
    # left the whole run, right its second half on its own scale: the early returns would flatten the gaps
    fig, (ax, late) = plt.subplots(1, 2, figsize=(12, 4))
    longest = longest_steps(spec, results)  # one x axis: arms of a smaller budget end early
    x = (np.arange(CURVE_BINS) + 0.5) * longest / CURVE_BINS
    tail = slice(CURVE_BINS // 2, None)
    tail_means = []
    for arm, trials in arms.items():
        if arm == SCRATCH:
            continue
        mean, half = _band(np.array([binned_curve(r["curve"], longest) for r in trials]))
        for axis, part in ((ax, slice(None)), (late, tail)):
            (line,) = axis.plot(x[part], mean[part], label=f"{arm} (n={len(trials)})")
            axis.fill_between(x[part], (mean - half)[part], (mean + half)[part], alpha=0.2, color=line.get_color())
        tail_means.append(mean[tail])
    ax.set_xlabel("env steps (all members)")
    ax.set_ylabel("training episode return")
    ax.set_title(f"{spec.family}: learning curves, 95 % CI over n seeds")
    ax.legend()
    late.set_xlabel("env steps (all members)")
    late.set_title("second half of the longest budget, scaled to the means")
    shown_tail = np.concatenate(tail_means) if tail_means else np.array([])
    if np.isfinite(shown_tail).any():
        low, high = np.nanmin(shown_tail), np.nanmax(shown_tail)
        pad = max(high - low, 1e-3) * 0.5
        late.set_ylim(low - pad, high + pad)  # the bands may leave it: the means decide the scale
    written.append(save_figure(fig, out / "learning_curves.png"))

    shown = [(a, t) for a, t in arms.items() if a != SCRATCH]
    for split in spec.evaluation.splits:
        written.append(_per_task(plt, spec, shown, split, "mean_return", out / f"per_task_{split}.png"))
        scored = [
            row["selected_score"] for _, trials in shown for r in trials for row in r["zero_shot"][split]["tasks"]
        ]
        if any(score.get("mean_velocity") is not None for score in scored):  # trials before it: blank
            written.append(_per_task(plt, spec, shown, split, "mean_velocity", out / f"velocity_{split}.png"))
        if any(score.get("success_rate") is not None for score in scored):
            written.append(_per_task(plt, spec, shown, split, "success_rate", out / f"success_{split}.png"))

    if spec.few_shot is not None:
        fig, ax = plt.subplots(figsize=(6, 4))
        budgets = list(spec.few_shot.finetune_steps)
        for arm, trials in arms.items():
            metrics = [trial_metrics(r) for r in trials]
            xs = ([] if arm == SCRATCH else [0]) + budgets
            keys = ([] if arm == SCRATCH else ["few_shot.before"]) + [f"few_shot.after_{m}" for m in budgets]
            rows = np.array([[m.get(k, np.nan) for k in keys] for m in metrics])
            mean, half = _band(rows)
            k = trials[0].get("k")
            label = (
                "SAC from scratch"
                if arm == SCRATCH
                else f"{arm}: " + ("its K=1 policy fine-tuned" if k == 1 else "best member fine-tuned")
            )
            ax.errorbar(xs, mean, yerr=half, marker="o", capsize=3, label=label)
        ax.set_xlabel("fine-tuning env steps")
        ax.set_ylabel("mean return on the few-shot tasks")
        ax.set_title(f"{spec.family}: few-shot, 95 % CI over seeds")
        ax.legend(fontsize=7)
        written.append(save_figure(fig, out / "few_shot.png"))
    return written


def _per_task(
    plt: Any, spec: ExperimentSpec, shown: list[tuple[str, list[dict[str, Any]]]], split: str, metric: str, path: Path
) -> Path:
    """Bars of the selector's ``metric`` per task and arm (CI whiskers over seeds); the oracle's return or
    success as dots."""
    n_tasks = len(shown[0][1][0]["zero_shot"][split]["tasks"]) if shown else 0
    fig, ax = plt.subplots(figsize=(max(6.0, 0.3 * n_tasks + 2), 4))
    width = 0.8 / max(len(shown), 1)
    for i, (arm, trials) in enumerate(shown):
        rows = [r["zero_shot"][split]["tasks"] for r in trials]
        tasks = [row["task_id"] for row in rows[0]]
        scores = [[row["selected_score"].get(metric) for row in r] for r in rows]
        mean, half = _band(np.array(scores, dtype=float))  # None (a metric the trial predates) is NaN
        pos = np.arange(len(tasks)) + i * width
        ax.bar(pos, mean, width, yerr=half, label=f"{arm} selector", capsize=2)
        if metric != "mean_velocity":  # the oracle's velocity is not what it is picked for
            ax.plot(
                pos, np.array([[row["oracle_score"][metric] for row in r] for r in rows]).mean(0), "k.", markersize=4
            )
        ax.set_xticks(np.arange(len(tasks)) + 0.4 - width / 2, tasks, rotation=90, fontsize=6)
    if metric == "mean_return":
        ax.set_ylabel("return (dots: oracle)")
        ax.set_title(f"{spec.family}: zero-shot per task, {split} split")
    elif metric == "success_rate":
        ax.set_ylabel("success rate (dots: oracle)")
        ax.set_ylim(0, 1.05)
        ax.set_title(f"{spec.family}: success per task, {split} split")
    else:
        ax.set_ylabel("velocity the task commands (m/s)")
        ax.set_title(f"{spec.family}: the selected member's velocity per task, {split} split")
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def save_figure(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
