"""GEA, greedy elimination: greedy max-coverage over a boolean coverage matrix (tasks x candidates).

Picking the candidate that covers the most still-uncovered tasks, K times, reaches (1 - 1/e) of
the best K-subset of the candidates (max coverage is submodular). The matrix comes from one of two
sources: parameter distances with the training tasks themselves as candidates, or, for tasks with
no parameters, evaluated returns (policy j covers task i when its return on i is within epsilon of
the best return anyone got on i).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pacman_ros.committee.cover import Cover, Norm, as_points, check_epsilon, evaluate_cover, pairwise_distance


def check_k(k: int, n: int) -> int:
    """K must be an integer in [1, n]: a member with no task of its own has nothing to learn."""
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= n:
        raise ValueError(f"k must be an integer between 1 and the number of tasks ({n}); got {k!r}")
    return int(k)


def greedy_max_coverage(covers: np.ndarray, k: int) -> list[int]:
    """K distinct candidate indices chosen greedily on ``covers`` (n_tasks, n_candidates), bool.

    Each pick maximises the number of newly covered tasks; ties go to the candidate covering most
    tasks in total, then to the lowest index. Once everything is covered, the remaining picks keep
    taking the best unpicked candidates by total coverage, so the committee still has K members.
    """
    covers = np.asarray(covers)
    if covers.ndim != 2 or covers.dtype != np.bool_:
        raise ValueError(f"covers must be a 2-D boolean matrix (tasks x candidates); got {covers.dtype} {covers.shape}")
    n, m = covers.shape
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= m:
        raise ValueError(f"k must be an integer between 1 and the number of candidates ({m}); got {k!r}")
    as_float = covers.astype(np.float32)  # counts stay exact in float32 up to 2**24 tasks
    total = covers.sum(axis=0).astype(np.float64)
    uncovered = np.ones(n, dtype=np.float32)
    picks: list[int] = []
    for _ in range(k):
        score = (uncovered @ as_float).astype(np.float64) * (
            n + 1
        ) + total  # lexicographic: new tasks first, then all tasks
        score[picks] = -1.0
        best = int(np.argmax(score))
        picks.append(best)
        uncovered[covers[:, best]] = 0.0
    return picks


def refine_picks(covers: np.ndarray, picks: list[int]) -> list[int]:
    """Local search after the greedy: swap one pick at a time for the candidate that covers most of
    what the other picks miss, when that strictly beats it. Coverage only grows, so it stops (at most
    n swaps); it repairs the greedy's typical failure, a dense first pick that leaves fragmented gaps.
    """
    as_float = covers.astype(np.float32)
    picks = list(picks)
    moved = True
    while moved:
        moved = False
        for j in range(len(picks)):
            rest = np.delete(np.asarray(picks), j)
            missed = ~covers[:, rest].any(axis=1) if rest.size else np.ones(covers.shape[0], dtype=bool)
            gain = missed.astype(np.float32) @ as_float
            best = int(np.argmax(gain))
            if gain[best] > gain[picks[j]]:
                picks[j] = best
                moved = True
    return picks


def gea_cover(params: np.ndarray, k: int, epsilon: float, norm: Norm = "linf", refine: bool = True) -> Cover:
    """GEA with the training tasks' own parameters as the candidate representatives.

    ``refine`` (default) runs ``refine_picks`` after the greedy; ``refine=False`` is the plain greedy
    with the (1 - 1/e) guarantee.
    """
    params = as_points(params)
    k = check_k(k, params.shape[0])
    covers = pairwise_distance(params, params, norm) <= check_epsilon(epsilon)
    picks = greedy_max_coverage(covers, k)
    if refine:
        picks = refine_picks(covers, picks)
    return evaluate_cover(params, params[picks], epsilon, norm)


@dataclass
class PolicyCover:
    """A committee chosen among already-evaluated policies (no task parameters needed)."""

    members: list[int]  # chosen policy indices (columns of the returns matrix), in pick order
    epsilon: float  # a task is covered by a policy whose return is within epsilon of its best return
    memberships: list[list[int]]  # per chosen policy, the tasks it covers
    uncovered: list[int]  # tasks no chosen policy covers
    coverage: float  # fraction of tasks covered


def return_coverage(returns: np.ndarray, epsilon: float) -> np.ndarray:
    """covers[i, j] = policy j is epsilon-optimal on task i, against the best evaluated return on task i."""
    r = np.asarray(returns, dtype=np.float64)
    if r.ndim != 2 or r.size == 0 or not np.all(np.isfinite(r)):
        raise ValueError(
            f"returns must be a non-empty 2-D array (tasks x policies) of finite numbers; got shape {r.shape}"
        )
    return r >= r.max(axis=1, keepdims=True) - check_epsilon(epsilon)


def gea_from_returns(returns: np.ndarray, k: int, epsilon: float, refine: bool = True) -> PolicyCover:
    """GEA on an evaluated-return matrix (tasks x policies): pick the K policies that cover most tasks."""
    covers = return_coverage(returns, epsilon)
    members = greedy_max_coverage(covers, k)
    if refine:
        members = refine_picks(covers, members)
    covered = covers[:, members].any(axis=1)
    return PolicyCover(
        members=members,
        epsilon=float(epsilon),
        memberships=[np.flatnonzero(covers[:, j]).tolist() for j in members],
        uncovered=np.flatnonzero(~covered).tolist(),
        coverage=float(covered.mean()),
    )
