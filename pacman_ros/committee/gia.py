"""GIA, greedy intersection: exact greedy max-coverage over all of R^d under the L-inf norm.

Under L-inf the epsilon-ball around task i is the box [theta_i - eps, theta_i + eps]. A point
covers exactly the tasks whose boxes contain it, and any set of tasks a point can cover is also
covered by the lower corner of their boxes' intersection, whose every coordinate is one of the
tasks' theta_j - eps. The grid of those lower edges (prod of the distinct lower edges per dimension,
about n^d points) therefore sees every coverable set, and each greedy pick is the best grid point.

Finding the pick: in 1-D by sorting (O(n log n) per pick); in d = 2 by a sweep over sorted
coordinates (gia_sweep.py), which finds the same point without the n^2 grid; in d >= 3 by matrix
products of 0/1 interval memberships (the grid count factorises over dimensions). That cost is
exponential in d, so GIA refuses grids over ``max_candidates`` there and points to the gradient method.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from pacman_ros.committee.budget import Budget
from pacman_ros.committee.cover import Cover, Norm, as_points, check_epsilon, check_k, check_norm, evaluate_cover
from pacman_ros.committee.gia_sweep import Box, Sweep2D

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
    search: str = "auto",
) -> Cover:
    """K greedy picks, each the point of R^d covering the most uncovered tasks (ties: most tasks in total).

    Each representative is the centre of the intersection of the boxes of all tasks its pick
    covers, which covers at least those tasks and keeps a margin from the boundary where it can.
    Once everything is covered, further picks avoid the boxes already chosen, so members differ.
    With ``refine`` (default) a local search then moves members one at a time while coverage grows;
    ``refine=False`` returns the plain greedy, the algorithm with the (1 - 1/e) guarantee.
    ``search`` finds each pick: "grid" counts every grid point (refused past ``max_candidates``),
    "sweep" sweeps sorted coordinates (d = 2 only; same picks, no grid), "auto" sweeps in d = 2.
    """
    if check_norm(norm) != "linf":
        raise ValueError(
            "GIA is exact only under the L-inf norm (epsilon-balls are boxes); "
            "use method 'gea' or 'gradient' for norm 'l2'"
        )
    if search not in SEARCHES:
        raise ValueError(f"search must be one of {', '.join(SEARCHES)}; got {search!r}")
    params = as_points(params)
    n, d = params.shape
    k = check_k(k, n)
    eps = check_epsilon(epsilon)
    budget = budget or Budget()
    lo, hi = params - eps, params + eps
    if search == "sweep" or (search == "auto" and d == 2):
        if d != 2:
            raise ValueError(f"GIA's sweep is for d = 2; got d={d} (use search 'grid')")
        find: Finder = _SweepSearch(lo, hi, budget)
    else:
        find = _GridSearch(params, lo, hi, eps, max_candidates, budget)
    everything = np.ones(n, dtype=bool)
    uncovered = everything.copy()
    boxes: list[Box] = []  # intersection box of each pick's tasks
    for _ in range(k):
        point = find(uncovered, True, [], -np.inf) if uncovered.any() else find(everything, False, boxes, -np.inf)
        if point is None:
            raise ValueError(
                f"k={k} is more members than there are distinct ways to cover these tasks; use a smaller k"
            )
        box = _box_at(point, lo, hi)
        boxes.append(box)
        uncovered &= ~_in_box(lo, hi, box)
    if refine:
        _refine(boxes, find, lo, hi)
    return evaluate_cover(params, np.stack([(b_lo + b_hi) / 2.0 for b_lo, b_hi in boxes]), eps, "linf", budget)


SEARCHES = ("auto", "grid", "sweep")  # how gia_cover finds a pick
# The best grid point for the tasks of ``mask``: most of them covered, ties (if the flag is set) to most tasks in
# total, then to the first point in grid order, never inside a box of the list; None when every point is inside
# or none scores more than the floor (the last argument).
Finder = Callable[[np.ndarray, bool, list[Box], float], "np.ndarray | None"]


class _GridSearch:
    """Count every grid point (the enumeration GIA is defined by): 1-D by sorting, d >= 2 by matrix products."""

    def __init__(
        self, params: np.ndarray, lo: np.ndarray, hi: np.ndarray, eps: float, max_candidates: int, budget: Budget
    ) -> None:
        n, d = params.shape
        size = grid_size(params, eps)
        if size > max_candidates:
            shown = f"{size:,}" if size < 10**15 else f"about 10^{math.log10(size):.0f}"
            raise ValueError(
                f"GIA would enumerate {shown} candidate points for n={n} tasks in d={d} (about n^d), more than "
                f"max_candidates={max_candidates:,}; use method 'gea' (greedy over sampled task candidates, "
                "--candidates) or 'gradient' (gradient-based coverage) for this instance"
            )
        self.lo, self.hi = lo, hi
        self.grids = [np.unique(lo[:, t]) for t in range(d)]
        if d >= 2:  # the 0/1 interval memberships (float32, grid values x tasks per dimension) and the counts
            budget.require(
                4.0 * (n * sum(g.size for g in self.grids) + size),
                f"GIA's interval memberships for n={n:,} tasks",
                "use method 'gea' (sampled candidates) or 'gradient', or raise --max-memory",
            )
        self.total = _grid_counts(self.grids, lo, hi, np.ones(n, dtype=bool))

    def __call__(self, mask: np.ndarray, tie: bool, exclude: list[Box], floor: float) -> np.ndarray | None:
        score = _grid_counts(self.grids, self.lo, self.hi, mask).astype(np.float64)
        if tie:
            score = score * (mask.size + 1) + self.total
        for box in exclude:
            score[_grid_in_box(self.grids, *box)] = -1.0
        if score.max() < 0 or not score.max() > floor:
            return None
        idx = np.unravel_index(int(np.argmax(score)), score.shape)
        return np.array([g[i] for g, i in zip(self.grids, idx)])


class _SweepSearch:
    """The same picks as ``_GridSearch`` in d = 2, from ``Sweep2D`` with the tie-break folded into the weights."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, budget: Budget) -> None:
        self.sweep = Sweep2D(lo, hi, budget)

    def __call__(self, mask: np.ndarray, tie: bool, exclude: list[Box], floor: float) -> np.ndarray | None:
        # The grid's score count * (n + 1) + total is a weighted count with weight n + 2 (in mask) or 1 (not).
        weights = mask * np.int64(mask.size + 1) + 1 if tie else mask.astype(np.int64)
        return self.sweep.best(weights, exclude, floor)


def _refine(boxes: list[Box], find: Finder, lo: np.ndarray, hi: np.ndarray) -> None:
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
            point = find(~others, False, [], float((_in_box(lo, hi, boxes[j]) & ~others).sum()))
            if point is not None:  # it covers more of the missed tasks than member j does
                boxes[j] = _box_at(point, lo, hi)
                moved = True


def _covering(lo: np.ndarray, hi: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Tasks whose boxes contain ``point`` (exact comparisons, no distance rounding)."""
    return np.all((lo <= point) & (point <= hi), axis=1)


def _box_at(point: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> Box:
    """Intersection box of all tasks whose boxes contain ``point``; its centre is the representative."""
    members = _covering(lo, hi, point)
    return lo[members].max(axis=0), hi[members].min(axis=0)


def _in_box(lo: np.ndarray, hi: np.ndarray, box: Box) -> np.ndarray:
    """Tasks covered by the centre of ``box``: their boxes contain it."""
    return _covering(lo, hi, (box[0] + box[1]) / 2.0)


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
