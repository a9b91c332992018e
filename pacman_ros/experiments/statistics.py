"""The statistics of a report, with the seed as the unit.

Every task of one trial is scored by the same trained networks, so the tasks of a seed are not independent
samples: an interval over task x seed pairs is far too narrow. Here the unit is the seed:
  - an arm's score at a seed is its mean over the tasks; over seeds, mean ± a Student-t 95 % interval;
  - one arm against another: the per-seed difference of those task means, with a t interval over the seeds
    both have ("no difference detected at N seeds" where it holds 0);
  - beside them, as rliable does (Agarwal et al., 2021): the interquartile mean (IQM) of the seed x task score
    matrix and the probability of improvement, each with a stratified bootstrap interval (seeds resampled
    within each task).
Bootstrap draws come from a fixed seed, so a report regenerated from the same results.json is the same.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

BOOTSTRAP_REPS = 2000  # stratified bootstrap resamples per interval
BOOTSTRAP_SEED = 0
NO_DIFFERENCE = "no difference detected"


def mean_ci(values: list[float]) -> dict[str, Any]:
    """Mean and the half-width of its 95 % Student-t confidence interval (None with one value)."""
    from scipy.stats import t

    n = len(values)
    mean = float(np.mean(values)) if n else None
    ci = float(t.ppf(0.975, n - 1) * np.std(values, ddof=1) / math.sqrt(n)) if n > 1 else None
    return {"mean": mean, "ci95": ci, "n": n}


def seed_difference(mine: dict[int, float], theirs: dict[int, float]) -> dict[str, Any]:
    """``mine`` minus ``theirs`` (each a score per seed) over the seeds both have: the per-seed differences,
    their mean ± t interval, and what the interval supports."""
    seeds = sorted(set(mine) & set(theirs))
    diffs = [mine[s] - theirs[s] for s in seeds]
    cell = mean_ci(diffs)
    return cell | {"seeds": seeds, "differences": diffs, "verdict": verdict(cell)}


def verdict(cell: dict[str, Any]) -> str:
    """'ahead' or 'behind' where the interval excludes 0, else "no difference detected at N seeds"."""
    mean, ci, n = cell["mean"], cell["ci95"], cell["n"]
    if mean is None or ci is None:
        return f"one seed: no interval (n={n})"
    if mean - ci > 0:
        return f"ahead at {n} seeds"
    if mean + ci < 0:
        return f"behind at {n} seeds"
    return f"{NO_DIFFERENCE} at {n} seeds"


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean of every score (the middle 50 %, rliable's aggregate)."""
    from scipy.stats import trim_mean

    return float(trim_mean(np.asarray(scores, dtype=float).ravel(), 0.25))


def _resample(scores: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Seeds (rows) drawn with replacement within each task (column): the stratified bootstrap."""
    runs, tasks = scores.shape
    rows = rng.integers(0, runs, size=(runs, tasks))
    return np.take_along_axis(scores, rows, axis=0)


def iqm_interval(scores: np.ndarray) -> dict[str, Any]:
    """IQM of a seeds x tasks matrix with its 95 % stratified bootstrap interval."""
    scores = np.asarray(scores, dtype=float)
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    draws = [iqm(_resample(scores, rng)) for _ in range(BOOTSTRAP_REPS)]
    low, high = np.percentile(draws, [2.5, 97.5])
    return {"iqm": iqm(scores), "low": float(low), "high": float(high), "seeds": scores.shape[0]}


def probability_of_improvement(mine: np.ndarray, theirs: np.ndarray) -> float:
    """P(a seed of ``mine`` scores above a seed of ``theirs`` on a task, ties half), averaged over the tasks:
    the Mann-Whitney statistic per task over its pairs of seeds (seeds x tasks matrices, same tasks)."""
    x, y = np.asarray(mine, dtype=float), np.asarray(theirs, dtype=float)
    above = (x[:, None, :] > y[None, :, :]).mean(axis=(0, 1))
    ties = (x[:, None, :] == y[None, :, :]).mean(axis=(0, 1))
    return float(np.mean(above + 0.5 * ties))


def improvement_interval(mine: np.ndarray, theirs: np.ndarray) -> dict[str, Any]:
    """Probability of improvement with its 95 % stratified bootstrap interval (each arm resampled on its own)."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    x, y = np.asarray(mine, dtype=float), np.asarray(theirs, dtype=float)
    draws = [probability_of_improvement(_resample(x, rng), _resample(y, rng)) for _ in range(BOOTSTRAP_REPS)]
    low, high = np.percentile(draws, [2.5, 97.5])
    return {"p": probability_of_improvement(x, y), "low": float(low), "high": float(high)}
