"""GEA, greedy elimination: greedy max-coverage over a boolean coverage matrix (tasks x candidates).

Picking the candidate that covers the most still-uncovered tasks, K times, reaches (1 - 1/e) of
the best K-subset of the candidates (max coverage is submodular). The matrix comes from parameter
distances, with the training tasks themselves as candidates.
"""

from __future__ import annotations

import heapq
import math
import sys

import numpy as np
from tqdm import tqdm

from pacman_ros.committee.budget import Budget
from pacman_ros.committee.cover import (
    Cover,
    Norm,
    as_points,
    check_epsilon,
    check_k,
    evaluate_cover,
    within,
    within_blocks,
)
from pacman_ros.committee.recentre import recentre_members

DEFAULT_CANDIDATES = 2048  # sampled candidates when the full tasks x tasks matrix does not fit the budget
DELTA = 0.01  # stochastic greedy: (1 - 1/e - DELTA) of the best K candidates, in expectation


def greedy_max_coverage(covers: np.ndarray, k: int) -> list[int]:
    """K distinct candidate indices chosen greedily on ``covers`` (n_tasks, n_candidates), bool.

    Each pick maximises the number of newly covered tasks; ties go to the candidate covering most
    tasks in total, then to the lowest index. Once everything is covered, the remaining picks keep
    taking the best unpicked candidates by total coverage, so the committee still has K members.
    """
    covers = np.asarray(covers)
    if covers.ndim != 2 or covers.dtype != np.bool_:
        raise ValueError(f"covers must be a 2-D boolean matrix (tasks x candidates); got {covers.dtype} {covers.shape}")
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= covers.shape[1]:
        raise ValueError(f"k must be an integer between 1 and the number of candidates ({covers.shape[1]}); got {k!r}")
    return lazy_greedy(np.ascontiguousarray(covers.T), int(k))


def lazy_greedy(by_candidate: np.ndarray, k: int) -> list[int]:
    """The greedy of ``greedy_max_coverage`` on a candidate-major (m, n) matrix, evaluated lazily (Minoux).

    A candidate's gain can only shrink as tasks get covered (submodularity), so its last gain is an
    upper bound: pop the best bound, recount just that candidate, and take it if it still beats every
    other bound. The picks, ties included, are exactly the plain greedy's; most candidates are never
    recounted, so a pick costs a few n-long counts instead of an n x m pass.
    """
    total = np.count_nonzero(by_candidate, axis=1)
    heap = [(-int(t), -int(t), j) for j, t in enumerate(total)]  # (-gain bound, -total, index): min-heap = greedy order
    heapq.heapify(heap)
    uncovered = np.ones(by_candidate.shape[1], dtype=bool)
    picks: list[int] = []
    while len(picks) < k:
        _, neg_total, j = heapq.heappop(heap)
        key = (-int(np.count_nonzero(by_candidate[j] & uncovered)), neg_total, j)
        if heap and key > heap[0]:
            heapq.heappush(heap, key)
            continue
        picks.append(j)
        uncovered &= ~by_candidate[j]
    return picks


def refine_picks(covers: np.ndarray, picks: list[int]) -> list[int]:
    """Local search after the greedy: swap one pick at a time for the candidate that covers most of
    what the other picks miss, when that strictly beats it. Coverage only grows, so it stops (at most
    n swaps); it repairs the greedy's typical failure, a dense first pick that leaves fragmented gaps.
    """
    return refine_lazily(np.ascontiguousarray(np.asarray(covers).T), picks)


def refine_lazily(by_candidate: np.ndarray, picks: list[int], budget: Budget | None = None) -> list[int]:
    """``refine_picks`` on a candidate-major (m, n) matrix, the same swaps in the same order.

    The best swap is found over the missed tasks only, in blocks of candidates taken in decreasing
    total coverage; blocks whose largest total is below the best gain so far cannot win and are skipped.
    """
    budget = budget or Budget()
    total = np.count_nonzero(by_candidate, axis=1)
    order = np.argsort(-total, kind="stable")
    picks = list(picks)
    moved = True
    while moved:
        moved = False
        for j in range(len(picks)):
            missed = ~by_candidate[np.delete(np.asarray(picks), j)].any(axis=0)
            idx = np.flatnonzero(missed)
            if idx.size == 0:
                continue
            best, best_gain = -1, -1
            for block in budget.rows(order.size, float(idx.size)):
                cand = order[block]
                if total[cand[0]] < best_gain:
                    break
                gains = np.count_nonzero(by_candidate[np.ix_(cand, idx)], axis=1)
                top = int(gains.max())
                if top >= best_gain:
                    first = int(cand[gains == top].min())
                    best, best_gain = (first, top) if top > best_gain else (min(best, first), top)
            if best_gain > np.count_nonzero(by_candidate[picks[j], idx]):
                picks[j] = best
                moved = True
    return picks


def stochastic_greedy(
    tasks: np.ndarray,
    candidates: np.ndarray,
    k: int,
    epsilon: float,
    norm: Norm,
    rng: np.random.Generator,
    delta: float = DELTA,
    budget: Budget | None = None,
    progress: bool = False,
) -> list[int]:
    """Stochastic greedy (Mirzasoleiman et al., AAAI 2015) for when the coverage matrix does not fit.

    Each pick counts the new coverage of only s = ceil(m / k * ln(1 / delta)) candidates drawn
    afresh from the unpicked ones, streaming over the still-uncovered tasks in chunks; the best of
    the sample wins (ties: lowest index). In expectation this reaches (1 - 1/e - delta) of the best
    K of the m candidates, with m ln(1 / delta) counts in all instead of the plain greedy's m K.
    """
    budget = budget or Budget()
    m = candidates.shape[0]
    s = min(m, math.ceil(m / k * math.log(1.0 / delta)))
    uncovered = np.ones(tasks.shape[0], dtype=bool)
    picks: list[int] = []
    for _ in tqdm(range(k), desc="gea picks", disable=not progress, leave=False, file=sys.stderr):
        unpicked = np.setdiff1d(np.arange(m), picks)
        sample = np.sort(rng.choice(unpicked, size=min(s, unpicked.size), replace=False))
        targets = tasks[uncovered] if uncovered.any() else tasks  # all covered: rank the rest by total coverage
        gains = np.zeros(sample.size, dtype=np.int64)
        for rows, block in within_blocks(candidates[sample], targets, epsilon, norm, budget):
            gains[rows] = np.count_nonzero(block, axis=1)
        best = int(sample[int(np.argmax(gains))])
        picks.append(best)
        for rows, block in within_blocks(tasks, candidates[best : best + 1], epsilon, norm, budget):
            uncovered[rows] &= ~block[:, 0]
    return picks


def gea_cover(
    params: np.ndarray,
    k: int,
    epsilon: float,
    norm: Norm = "linf",
    refine: bool = True,
    candidates: int | None = None,
    seed: int = 0,
    budget: Budget | None = None,
    progress: bool = False,
    recentre: bool = True,
) -> Cover:
    """GEA with the training tasks' own parameters as the candidate representatives.

    ``candidates`` bounds how many tasks are candidates (a seeded uniform sample); None takes all
    tasks while the tasks x candidates boolean matrix fits ``budget``, else ``DEFAULT_CANDIDATES``.
    When the matrix fits, the exact greedy runs on it lazily (plus ``refine_picks`` unless
    ``refine=False``: the plain greedy, with the (1 - 1/e) guarantee over the candidates); when it does
    not, ``stochastic_greedy`` streams it in chunks instead ((1 - 1/e - delta) in expectation, no refine).
    With ``recentre`` (default) the picks are then polished by ``recentre_members`` (L-inf): members may
    move off the tasks to free centres, and coverage never falls; ``recentre=False`` keeps task centres.
    """
    params = as_points(params)
    n = params.shape[0]
    k = check_k(k, n)
    eps = check_epsilon(epsilon)
    budget = budget or Budget()
    rng = np.random.default_rng(seed)
    pool = candidate_pool(n, k, candidates, budget, rng)
    if float(pool.size) * n <= budget.max_memory:
        by_candidate = within(params[pool], params, eps, norm, budget, progress)
        picks = lazy_greedy(by_candidate, k)
        if refine:
            picks = refine_lazily(by_candidate, picks, budget)
        del by_candidate
    else:
        picks = stochastic_greedy(params, params[pool], k, eps, norm, rng, budget=budget, progress=progress)
    reps = params[pool[picks]]
    if recentre:
        reps = recentre_members(params, reps, eps, norm, seed, budget)
    return evaluate_cover(params, reps, eps, norm, budget)


def candidate_pool(n: int, k: int, candidates: int | None, budget: Budget, rng: np.random.Generator) -> np.ndarray:
    """Sorted indices of the tasks GEA may pick: all of them, or a seeded uniform sample of ``candidates``."""
    if candidates is None:
        candidates = n if float(n) * n <= budget.max_memory else min(n, DEFAULT_CANDIDATES)
    if isinstance(candidates, bool) or not isinstance(candidates, (int, np.integer)) or not k <= candidates:
        raise ValueError(f"candidates must be an integer >= k ({k}); got {candidates!r}")
    if candidates >= n:
        return np.arange(n)
    return np.sort(rng.choice(n, size=int(candidates), replace=False))
