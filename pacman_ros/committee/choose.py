"""Choosing K and epsilon: the smallest committee for a coverage target, the tightest radius for a K.

Both trade committee size against how specialised each member can be: fewer members are cheaper to
train and serve, a smaller epsilon makes each member's cluster more homogeneous.
"""

from __future__ import annotations

import numpy as np

from pacman_ros.committee import build_cover
from pacman_ros.committee.budget import Budget
from pacman_ros.committee.cover import Cover, Norm, as_points, check_epsilon, check_k, pairwise_distance

ROUNDING_SLACK = 1e-9  # relative; a task exactly at distance epsilon must not fall out under rounding


def smallest_k(
    params: np.ndarray,
    epsilon: float,
    target: float = 1.0,
    method: str = "gia",
    norm: Norm = "linf",
    seed: int = 0,
    k_max: int | None = None,
    budget: Budget | None = None,
    recentre: bool = True,
) -> tuple[int, Cover]:
    """The smallest K in 1..k_max (default n) whose ``method`` cover reaches ``target`` coverage.

    Tried in increasing order, because only the greedy methods are monotone in K. ValueError if
    even ``k_max`` members fall short, with the best coverage reached.
    """
    params = as_points(params)
    check_epsilon(epsilon)
    if not 0.0 < target <= 1.0:
        raise ValueError(f"target coverage must be in (0, 1]; got {target!r}")
    k_max = check_k(params.shape[0] if k_max is None else k_max, params.shape[0])
    best = 0.0
    for k in range(1, k_max + 1):
        cover = build_cover(params, k, epsilon, method, norm, seed, budget, recentre=recentre)
        if cover.coverage >= target - 1e-12:
            return k, cover
        best = max(best, cover.coverage)
    raise ValueError(
        f"no K <= {k_max} reaches coverage {target} at epsilon={epsilon} with {method}; "
        f"best was {best:.3f}: raise epsilon or k_max"
    )


def epsilon_candidates(params: np.ndarray, norm: Norm = "linf", budget: Budget | None = None) -> np.ndarray:
    """Sorted radii at which full coverage can first become possible.

    A centre placed on a task covers another at their distance D; a free centre between two tasks
    covers both from D/2 (exactly so under L-inf, where the critical radius of any set is half its
    largest pairwise distance). Each value gets a relative ``ROUNDING_SLACK`` on top.
    """
    dist = pairwise_distance(params, params, norm, budget)
    values = dist[np.triu_indices(dist.shape[0], k=1)]
    values = np.unique(np.concatenate([values, values / 2.0]))
    values = values[values > 0] * (1.0 + ROUNDING_SLACK)
    return values if values.size else np.array([ROUNDING_SLACK])


def smallest_epsilon(
    params: np.ndarray,
    k: int,
    method: str = "gia",
    norm: Norm = "linf",
    seed: int = 0,
    budget: Budget | None = None,
    recentre: bool = True,
) -> tuple[float, Cover]:
    """The smallest epsilon at which ``method`` with K members covers every task.

    Bisection over ``epsilon_candidates`` (the sorted pairwise distances and their halves), which
    assumes the method covers more as epsilon grows; the returned cover is always verified full.
    """
    params = as_points(params)
    k = check_k(k, params.shape[0])
    values = epsilon_candidates(params, norm, budget)
    lo, hi = 0, values.size - 1
    top = build_cover(params, k, float(values[hi]), method, norm, seed, budget, recentre=recentre)
    if top.coverage < 1.0:
        raise ValueError(
            f"{method} with k={k} does not cover every task even at epsilon={values[hi]:.6g} "
            f"(the largest pairwise distance); try another method"
        )
    best = (float(values[hi]), top)
    while lo < hi:
        mid = (lo + hi) // 2
        cover = build_cover(params, k, float(values[mid]), method, norm, seed, budget, recentre=recentre)
        if cover.coverage >= 1.0:
            best, hi = (float(values[mid]), cover), mid
        else:
            lo = mid + 1
    return best
