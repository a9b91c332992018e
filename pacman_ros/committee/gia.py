"""GIA, greedy intersection: exact greedy max-coverage over all of R^d under the L-inf norm.

Under L-inf the epsilon-ball around task i is the box [theta_i - eps, theta_i + eps]. A point
covers exactly the tasks whose boxes contain it, and any set of tasks a point can cover is also
covered by the lower corner of their boxes' intersection, whose every coordinate is one of the
tasks' theta_j - eps. Enumerating that grid (prod of the distinct lower edges per dimension, about
n^d points) therefore sees every coverable set, and each greedy pick is the best point in R^d.

The count over the grid is done with sorting in 1-D (O(n log n) per pick) and with matrix
products of 0/1 interval memberships in d >= 2 (the grid count factorises over dimensions).
The cost is exponential in d, so GIA refuses grids over ``max_candidates`` and points to the
gradient method instead.
"""

from __future__ import annotations

import math

import numpy as np

from pacman_ros.committee.budget import Budget
from pacman_ros.committee.cover import Cover, Norm, as_points, check_epsilon, check_norm, evaluate_cover
from pacman_ros.committee.gea import check_k

MAX_CANDIDATES = 20_000_000  # grid points; at this size one d=2 pick is a ~4472^3 matrix product (seconds)


def grid_size(params: np.ndarray, epsilon: float) -> int:
    """Number of candidate points GIA would enumerate on ``params`` (product of distinct lower edges)."""
    lo = as_points(params) - check_epsilon(epsilon)
    return math.prod(int(np.unique(lo[:, t]).size) for t in range(lo.shape[1]))


def gia_cover(
    params: np.ndarray,
    k: int,
    epsilon: float,
    norm: Norm = "linf",
    max_candidates: int = MAX_CANDIDATES,
    refine: bool = True,
    budget: Budget | None = None,
) -> Cover:
    """K greedy picks, each the point of R^d covering the most uncovered tasks (ties: most tasks in total).

    Each representative is the centre of the intersection of the boxes of all tasks its pick
    covers, which covers at least those tasks and keeps a margin from the boundary where it can.
    Once everything is covered, further picks avoid the boxes already chosen, so members differ.
    With ``refine`` (default) a local search then moves members one at a time while coverage grows;
    ``refine=False`` returns the plain greedy, the algorithm with the (1 - 1/e) guarantee.
    """
    if check_norm(norm) != "linf":
        raise ValueError(
            "GIA is exact only under the L-inf norm (epsilon-balls are boxes); "
            "use method 'gea' or 'gradient' for norm 'l2'"
        )
    params = as_points(params)
    n, d = params.shape
    k = check_k(k, n)
    eps = check_epsilon(epsilon)
    size = grid_size(params, eps)
    if size > max_candidates:
        shown = f"{size:,}" if size < 10**15 else f"about 10^{math.log10(size):.0f}"
        raise ValueError(
            f"GIA would enumerate {shown} candidate points for n={n} tasks in d={d} (about n^d), more than "
            f"max_candidates={max_candidates:,}; use method 'gea' (greedy over sampled task candidates, --candidates) "
            "or 'gradient' (gradient-based coverage) for this instance"
        )
    lo, hi = params - eps, params + eps
    grids = [np.unique(lo[:, t]) for t in range(d)]
    budget = budget or Budget()
    if d >= 2:  # the 0/1 interval memberships (float32, grid values x tasks per dimension) and the counts
        budget.require(
            4.0 * (n * sum(g.size for g in grids) + size),
            f"GIA's interval memberships for n={n:,} tasks",
            "use method 'gea' (sampled candidates) or 'gradient', or raise --max-memory",
        )
    total = _grid_counts(grids, lo, hi, np.ones(n, dtype=bool))
    uncovered = np.ones(n, dtype=bool)
    boxes: list[tuple[np.ndarray, np.ndarray]] = []  # intersection box of each pick's tasks
    for _ in range(k):
        if uncovered.any():
            score = _grid_counts(grids, lo, hi, uncovered).astype(np.float64) * (n + 1) + total
        else:
            score = total.astype(np.float64)
            for box in boxes:
                score[_grid_in_box(grids, *box)] = -1.0
            if score.max() < 0:
                raise ValueError(
                    f"k={k} is more members than there are distinct ways to cover these tasks; use a smaller k"
                )
        box = _box_at(grids, np.unravel_index(int(np.argmax(score)), score.shape), lo, hi)
        boxes.append(box)
        uncovered &= ~_in_box(lo, hi, box)
    if refine:
        _refine(boxes, grids, lo, hi)
    return evaluate_cover(params, np.stack([(b_lo + b_hi) / 2.0 for b_lo, b_hi in boxes]), eps, "linf", budget)


def _refine(
    boxes: list[tuple[np.ndarray, np.ndarray]], grids: list[np.ndarray], lo: np.ndarray, hi: np.ndarray
) -> None:
    """Local search after the greedy: move one member at a time to its exact best position.

    Member j is re-placed at the grid point covering the most tasks the other members miss, when
    that strictly beats its current count. Coverage only grows, so this stops (at most n moves);
    it repairs the greedy's typical failure, a dense first pick that leaves fragmented gaps.
    """
    moved = True
    while moved:
        moved = False
        for j in range(len(boxes)):
            others = np.zeros(lo.shape[0], dtype=bool)
            for i, box in enumerate(boxes):
                if i != j:
                    others |= _in_box(lo, hi, box)
            if others.all():
                continue
            counts = _grid_counts(grids, lo, hi, ~others)
            current = int((_in_box(lo, hi, boxes[j]) & ~others).sum())
            if counts.max() > current:
                boxes[j] = _box_at(grids, np.unravel_index(int(np.argmax(counts)), counts.shape), lo, hi)
                moved = True


def _box_at(grids: list[np.ndarray], idx: tuple, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Intersection box of all tasks whose boxes contain grid point ``idx``; its centre is the representative."""
    point = np.array([g[i] for g, i in zip(grids, idx)])
    members = np.all((lo <= point) & (point <= hi), axis=1)
    return lo[members].max(axis=0), hi[members].min(axis=0)


def _in_box(lo: np.ndarray, hi: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Tasks covered by the centre of ``box``: their boxes contain it (exact, no distance rounding)."""
    centre = (box[0] + box[1]) / 2.0
    return np.all((lo <= centre) & (centre <= hi), axis=1)


def _grid_counts(grids: list[np.ndarray], lo: np.ndarray, hi: np.ndarray, tasks: np.ndarray) -> np.ndarray:
    """For every grid point, how many of the selected ``tasks`` (bool mask) have a box containing it."""
    if len(grids) == 1:
        # Interval stabbing: #(lo_i <= g) - #(hi_i < g), by binary search on sorted edges.
        g = grids[0]
        lo_s, hi_s = np.sort(lo[tasks, 0]), np.sort(hi[tasks, 0])
        return np.searchsorted(lo_s, g, side="right") - np.searchsorted(hi_s, g, side="left")
    # inside[t][a, i] = grid value a of dimension t lies in task i's interval there; then
    # count[a_0..a_{d-1}] = sum_i prod_t inside[t][a_t, i]: a loop over the leading d-2 dimensions and
    # a matrix product (float32 is exact for counts below 2**24) for the last two.
    lo, hi = lo[tasks], hi[tasks]
    mats = [((lo[:, t] <= g[:, None]) & (g[:, None] <= hi[:, t])).astype(np.float32) for t, g in enumerate(grids)]
    out = np.empty(tuple(g.size for g in grids), dtype=np.int32)
    for lead in np.ndindex(*out.shape[:-2]):
        w = np.ones(mats[0].shape[1], dtype=np.float32)
        for t, a in enumerate(lead):
            w = w * mats[t][a]
        out[lead] = np.rint((mats[-2] * w) @ mats[-1].T)
    return out


def _grid_in_box(grids: list[np.ndarray], box_lo: np.ndarray, box_hi: np.ndarray) -> np.ndarray:
    """Boolean grid mask of the points inside an axis-aligned box (separable per dimension)."""
    mask = np.ones((), dtype=bool)
    for t, g in enumerate(grids):
        mask = np.logical_and.outer(mask, (box_lo[t] <= g) & (g <= box_hi[t]))
    return mask
