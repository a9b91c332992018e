"""Recentre: a polish after a cover is chosen, moving members to the middle of their tasks (L-inf).

Under L-inf the points that cover a set of tasks S form the intersection of their epsilon-boxes. It
is not empty exactly when S spreads over at most 2 epsilon in every coordinate, and its centre is S's
coordinate-wise midrange (max + min) / 2. Two moves follow, and neither can lower coverage:

- **Grow.** A member's tasks all lie within epsilon of it, so the midrange of its tasks covers every
  one of them again, with the widest margin, and may reach tasks just outside. Taken while that adds
  tasks no other member covers (in high d a centre a little off a cluster's middle misses most of
  the cluster; a few moves bring it to the middle).
- **Swap.** The member with the fewest tasks of its own (covered by no other member; an idle member
  has none) is replaced by a better free centre for the tasks the others miss, when that covers
  strictly more of them. Candidates: a seeded sample of the missed tasks, each also lifted to the
  midrange of the missed tasks within 2 epsilon of it (every task one ball can share with it). The
  lift covers a whole cluster that no task-centred ball covers, whenever the cluster's spread allows.

This is what GIA does for its picks (the centre of the box intersection), applied to covers whose
members started at a task (GEA) or where a gradient run left them. Representatives then need not
be tasks: the manifest and the selector take any parameter vector. A member moves only when the
cover gains tasks, so a cover nothing can improve (a full one, say) comes back unchanged.
"""

from __future__ import annotations

import numpy as np

from pacman_ros.committee.budget import Budget
from pacman_ros.committee.cover import Norm, as_points, check_epsilon, check_norm, within

MAX_MOVES = 20  # grow moves per member, and swaps per cover; each strictly adds tasks
SAMPLES = 32  # missed tasks tried as swap candidates (each also lifted to its neighbourhood's midrange)


def recentre_members(
    params: np.ndarray,
    representatives: np.ndarray,
    epsilon: float,
    norm: Norm = "linf",
    seed: int = 0,
    budget: Budget | None = None,
    samples: int = SAMPLES,
) -> np.ndarray:
    """``representatives`` (K, d) grown and swapped as above while they gain tasks of ``params`` (n, d).

    Every move raises coverage: a grown member covers a strict superset of its tasks, a swapped one
    more of what the others miss. Returned unchanged under ``norm`` "l2", where the midrange of a
    member's tasks need not cover them.
    """
    params = as_points(params)
    reps = as_points(representatives, "representatives", dim=params.shape[1]).copy()
    eps = check_epsilon(epsilon)
    if check_norm(norm) != "linf":
        return reps
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ValueError(f"samples must be an integer >= 1; got {samples!r}")
    budget = budget or Budget()
    rng = np.random.default_rng(seed)
    inside = within(params, reps, eps, norm, budget)
    for k in range(reps.shape[0]):
        reps[k], inside[:, k] = _grow(params, reps[k], inside, k, eps, budget)
    for _ in range(MAX_MOVES):
        shared = inside.sum(axis=1)
        own = np.count_nonzero(inside & (shared == 1)[:, None], axis=0)
        k = int(np.argmin(own))
        missed = np.flatnonzero(shared - inside[:, k] == 0)
        if missed.size <= own[k]:
            break
        centre, gain = _best_free_centre(params[missed], eps, rng, samples, budget)
        if gain <= own[k]:
            break
        reps[k] = centre
        inside[:, k] = within(params, centre[None], eps, norm, budget)[:, 0]
        reps[k], inside[:, k] = _grow(params, reps[k], inside, k, eps, budget)
        budget.check_time("recentring the cover")
    return reps


def _midrange(points: np.ndarray) -> np.ndarray:
    """Coordinate-wise (max + min) / 2: the centre of the box intersection of the points' epsilon-boxes."""
    return (points.max(axis=0) + points.min(axis=0)) / 2.0


def _grow(
    params: np.ndarray, centre: np.ndarray, inside: np.ndarray, k: int, eps: float, budget: Budget
) -> tuple[np.ndarray, np.ndarray]:
    """Member ``k`` (at ``centre``, covering ``inside[:, k]``) moved to its tasks' midrange while the cover gains."""
    mask = inside[:, k].copy()
    fresh = (inside.sum(axis=1) - mask) == 0  # tasks no other member covers
    for _ in range(MAX_MOVES):
        if not mask.any():
            break
        moved = _midrange(params[mask])
        now = within(params, moved[None], eps, "linf", budget)[:, 0]
        # A move could lose a task only by rounding, on a spread of exactly 2 epsilon: then it is not taken.
        if (mask & ~now).any() or np.count_nonzero(now & fresh) <= np.count_nonzero(mask & fresh):
            break
        centre, mask = moved, now
    return centre, mask


def _best_free_centre(
    missed: np.ndarray, eps: float, rng: np.random.Generator, samples: int, budget: Budget
) -> tuple[np.ndarray, int]:
    """The candidate covering most of the ``missed`` tasks (m, d), and how many: sampled tasks and their lifts."""
    pool = missed[np.sort(rng.choice(missed.shape[0], min(samples, missed.shape[0]), replace=False))]
    near = within(pool, missed, 2.0 * eps, "linf", budget)  # every missed task one ball can share with each
    candidates = np.concatenate([pool, np.stack([_midrange(missed[row]) for row in near])])
    gains = np.count_nonzero(within(missed, candidates, eps, "linf", budget), axis=0)
    best = int(np.argmax(gains))
    return candidates[best], int(gains[best])
