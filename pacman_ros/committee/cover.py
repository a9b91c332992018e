"""Epsilon-parameter covers: distances, coverage of a set of representatives, member selection.

Everything else in the committee package produces representatives; this file is the single
definition of what "task i is covered by member k" means (distance <= epsilon), so that the
clustering tools, the manifest loader and the ROS selector can never disagree about it.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np
from tqdm import tqdm

from pacman_ros.committee.budget import Budget

Norm = Literal["linf", "l2"]
NORMS: tuple[str, ...] = get_args(Norm)


def check_norm(norm: str) -> Norm:
    """Return ``norm`` if it is a known norm; ValueError naming the known ones otherwise."""
    if norm not in NORMS:
        raise ValueError(f"norm must be one of {', '.join(NORMS)}; got {norm!r}")
    return norm  # type: ignore[return-value]


def check_k(k: int, n: int) -> int:
    """K must be an integer in [1, n]: a member with no task of its own has nothing to learn."""
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= n:
        raise ValueError(f"k must be an integer between 1 and the number of tasks ({n}); got {k!r}")
    return int(k)


def as_points(x: np.ndarray, name: str = "params", dim: int | None = None) -> np.ndarray:
    """Validate an (n, d) array of finite numbers and return it as float64.

    Shared by every entry point so bad input fails early with the same message.
    """
    arr = np.asarray(x)
    if arr.ndim != 2 or arr.shape[1] < 1:
        raise ValueError(f"{name} must be a 2-D array of shape (n, d) with d >= 1; got shape {arr.shape}")
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise ValueError(f"{name} must hold numbers; got dtype {arr.dtype}")
    if dim is not None and arr.shape[1] != dim:
        raise ValueError(f"{name} must have {dim} columns (the parameter dimension); got {arr.shape[1]}")
    arr = arr.astype(np.float64, copy=False)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return arr


def check_epsilon(epsilon: float) -> float:
    """Epsilon must be a finite positive number: a zero radius covers nothing useful."""
    eps = float(epsilon)
    if not np.isfinite(eps) or eps <= 0.0:
        raise ValueError(f"epsilon must be a finite number > 0; got {epsilon!r}")
    return eps


def pairwise_distance(a: np.ndarray, b: np.ndarray, norm: Norm = "linf", budget: Budget | None = None) -> np.ndarray:
    """Distances between the rows of ``a`` (n, d) and ``b`` (m, d), shape (n, m).

    The (n, m) result must fit ``budget``; it is filled in blocks so that n x m x d never has to.
    Covers of many tasks use ``within_blocks`` instead, which never holds all the pairs.
    """
    norm = check_norm(norm)
    a = as_points(a, "a")
    b = as_points(b, "b", dim=a.shape[1])
    budget = budget or Budget()
    budget.require(
        8.0 * a.shape[0] * b.shape[0],
        f"a {a.shape[0]:,} x {b.shape[0]:,} distance matrix",
        "give --epsilon instead of searching for it, or raise --max-memory",
    )
    out = np.empty((a.shape[0], b.shape[0]))
    for rows, cols in _blocks(a.shape[0], b.shape[0], 8.0 * a.shape[1], budget):
        for col in cols:
            out[rows, col] = _distances(a[rows], b[col], norm)
    return out


def _distances(a: np.ndarray, b: np.ndarray, norm: Norm) -> np.ndarray:
    """Dense (n, m) distances of two small blocks: the one formula every distance here comes from."""
    # Direct differences (not the |a|^2 - 2ab + |b|^2 trick): exact zeros and no cancellation.
    diff = a[:, None, :] - b[None, :, :]
    if norm == "linf":
        return np.abs(diff).max(axis=2)
    return np.sqrt(np.einsum("nmd,nmd->nm", diff, diff))


def _blocks(n: int, m: int, pair_bytes: float, budget: Budget) -> Iterator[tuple[slice, list[slice]]]:
    """Row blocks of an n x m pair grid, each with the column blocks that keep one temporary within a chunk.

    All m columns go in one block unless a single row of pairs (``pair_bytes`` each) is already too big.
    """
    cols = list(budget.rows(m, pair_bytes))
    width = cols[0].stop - cols[0].start if cols else 1
    for rows in budget.rows(n, pair_bytes * width):
        yield rows, cols


PRUNE_HEAD = 8  # L-inf: coordinates tested on every pair before only the surviving pairs see the rest
PRUNE_STEP = 32  # coordinates per later pass over the survivors
GROUP_LEAF = 128  # L-inf, d > PRUNE_HEAD: columns per bounding box whose pairs are settled all at once


def within_blocks(
    a: np.ndarray,
    b: np.ndarray,
    epsilon: float,
    norm: Norm = "linf",
    budget: Budget | None = None,
    progress: bool = False,
) -> Iterator[tuple[slice, np.ndarray]]:
    """``||a_i - b_j|| <= epsilon`` for all pairs, yielded as (row slice of ``a``, bool block (rows, m)).

    The same booleans as ``pairwise_distance(a, b) <= epsilon``, computed in chunks sized by ``budget``
    without ever holding n x m distances. Under L-inf a pair is dropped as soon as one coordinate
    differs by more than epsilon (the maximum is exact, so nothing changes but the work): in high d
    most pairs go after the first ``PRUNE_HEAD`` coordinates. In high d with many columns, the columns
    are also grouped into tight bounding boxes (``_box_groups``): a box inside a row's ball, or apart
    from it in one coordinate, settles all its pairs at once, so dense clusters cost one test per box.
    """
    norm = check_norm(norm)
    eps = check_epsilon(epsilon)
    budget = budget or Budget()
    a = as_points(a, "a")
    b = as_points(b, "b", dim=a.shape[1])
    d = a.shape[1]
    grouped = norm == "linf" and d > PRUNE_HEAD and b.shape[0] >= 4 * GROUP_LEAF
    if grouped:
        perm, cuts = _box_groups(b)
        b = b[perm]
        g_lo, g_hi = (np.ascontiguousarray(f.reduceat(b, cuts[:-1], axis=0).T) for f in (np.minimum, np.maximum))
    pair_bytes = 8.0 * (min(d, max(PRUNE_HEAD, PRUNE_STEP)) if norm == "linf" else d) + 16.0
    a_head, b_head = (np.ascontiguousarray(x[:, :PRUNE_HEAD].T) for x in (a, b))
    with tqdm(
        total=a.shape[0], desc="coverage", unit="task", disable=not progress, leave=False, file=sys.stderr
    ) as bar:
        if grouped:
            row_bytes = b.shape[0] * 2.0 + 40.0 * (cuts.size - 1)  # the block, its unpermuted copy, box tests
            blocks: Iterator[tuple[slice, list[slice]]] = ((rows, []) for rows in budget.rows(a.shape[0], row_bytes))
        else:
            blocks = _blocks(a.shape[0], b.shape[0], pair_bytes, budget)
        for rows, cols in blocks:
            out = np.empty((rows.stop - rows.start, b.shape[0]), dtype=bool)
            if grouped:
                out[:, perm] = _linf_within_boxes(a[rows], b, a_head[:, rows], b_head, g_lo, g_hi, cuts, eps)
            for col in cols:
                out[:, col] = (
                    _linf_within(a[rows], b[col], a_head[:, rows], b_head[:, col], eps)
                    if norm == "linf"
                    else _distances(a[rows], b[col], norm) <= eps
                )
            budget.check_time("counting coverage")
            bar.update(rows.stop - rows.start)
            yield rows, out


def _box_groups(b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A kd-tree order of ``b``'s rows and its leaves' boundaries: median splits on the widest coordinate.

    Leaves hold at most ``GROUP_LEAF`` rows, close together in every coordinate where the points cluster.
    """
    order = np.arange(b.shape[0])
    leaves, stack = [], [(0, b.shape[0])]
    while stack:
        start, stop = stack.pop()
        if stop - start <= GROUP_LEAF:
            leaves.append(start)
            continue
        pts = b[order[start:stop]]
        t = int(np.argmax(pts.max(axis=0) - pts.min(axis=0)))
        half = (stop - start) // 2
        order[start:stop] = order[start:stop][np.argpartition(pts[:, t], half)]
        stack += [(start + half, stop), (start, start + half)]
    return order, np.array(sorted(leaves) + [b.shape[0]])


def _linf_within_boxes(
    a: np.ndarray,
    b: np.ndarray,
    a_head: np.ndarray,
    b_head: np.ndarray,
    g_lo: np.ndarray,
    g_hi: np.ndarray,
    cuts: np.ndarray,
    eps: float,
) -> np.ndarray:
    """``_linf_within`` of ``a`` against ``b`` whose rows come in boxes [cuts[g], cuts[g + 1]) spanning g_lo..g_hi.

    Rounding is monotone, so when |a_t - g| <= eps at both box edges g in every coordinate t, it holds for
    every point of the box, and when a_t is more than eps past one edge, for none: those (row, box) pairs
    are exact without looking at the points. Only the rest go through ``_linf_within``.
    """
    near = np.full((a.shape[0], cuts.size - 1), -np.inf)  # max over t of the farther edge's gap
    gap = np.full_like(near, np.inf)  # min over t of the signed gap to the nearer edge (< -eps: apart)
    for t in range(a.shape[1]):
        above, below = g_hi[t] - a[:, t : t + 1], a[:, t : t + 1] - g_lo[t]
        np.maximum(near, np.maximum(above, below), out=near)
        np.minimum(gap, np.minimum(above, below), out=gap)
    inside = near <= eps
    out = np.repeat(inside, np.diff(cuts), axis=1)
    unsure = ~inside & (gap >= -eps)
    for g in np.flatnonzero(unsure.any(axis=0)):
        rows, cols = np.flatnonzero(unsure[:, g]), slice(cuts[g], cuts[g + 1])
        out[rows, cols] = _linf_within(a[rows], b[cols], a_head[:, rows], b_head[:, cols], eps)
    return out


def _linf_within(a: np.ndarray, b: np.ndarray, a_head: np.ndarray, b_head: np.ndarray, eps: float) -> np.ndarray:
    """(n, m) bool: every coordinate of a_i - b_j within eps; later coordinates only for the surviving pairs.

    ``a_head`` and ``b_head`` are the first coordinates transposed (head, n) and (head, m), so that the
    test every pair goes through runs on contiguous rows, one coordinate at a time.
    """
    inside = np.abs(a_head[0][:, None] - b_head[0][None, :]) <= eps
    for t in range(1, a_head.shape[0]):
        inside &= np.abs(a_head[t][:, None] - b_head[t][None, :]) <= eps
    if a_head.shape[0] == a.shape[1]:
        return inside
    i, j = np.nonzero(inside)
    for start in range(a_head.shape[0], a.shape[1], PRUNE_STEP):
        stop = min(a.shape[1], start + PRUNE_STEP)
        keep = (np.abs(a[i, start:stop] - b[j, start:stop]) <= eps).all(axis=1)
        i, j = i[keep], j[keep]
    inside[:] = False
    inside[i, j] = True
    return inside


def within(
    a: np.ndarray,
    b: np.ndarray,
    epsilon: float,
    norm: Norm = "linf",
    budget: Budget | None = None,
    progress: bool = False,
) -> np.ndarray:
    """The whole (n, m) bool matrix of ``within_blocks``; it must fit ``budget`` (one byte per pair)."""
    budget = budget or Budget()
    a = as_points(a, "a")
    b = as_points(b, "b", dim=a.shape[1])
    budget.require(
        float(a.shape[0]) * b.shape[0],
        f"a {a.shape[0]:,} x {b.shape[0]:,} coverage matrix",
        "cover fewer tasks or candidates at once, or raise --max-memory",
    )
    out = np.empty((a.shape[0], b.shape[0]), dtype=bool)
    for rows, block in within_blocks(a, b, epsilon, norm, budget, progress):
        out[rows] = block
    return out


@dataclass
class Cover:
    """The result of covering a set of tasks with K representatives."""

    representatives: np.ndarray  # (K, d) float64: the members' centres in parameter space
    epsilon: float  # cover radius: task i is in cluster k iff ||theta_i - c_k|| <= epsilon
    norm: Norm  # "linf" (the paper's default) or "l2"
    memberships: list[list[int]]  # per member, sorted indices of the tasks within epsilon (clusters overlap)
    uncovered: list[int]  # sorted indices of tasks no representative covers; reported, never reassigned
    coverage: float  # fraction of tasks covered, in [0, 1]

    @property
    def k(self) -> int:
        """Number of members."""
        return int(self.representatives.shape[0])

    @property
    def covered(self) -> int:
        """Number of tasks covered by at least one member (derived, so it cannot go stale)."""
        members = set().union(*self.memberships) if self.memberships else set()
        return len(members)


def evaluate_cover(
    params: np.ndarray, representatives: np.ndarray, epsilon: float, norm: Norm = "linf", budget: Budget | None = None
) -> Cover:
    """Coverage, overlapping memberships and uncovered tasks of ``representatives`` on ``params``."""
    params = as_points(params)
    reps = as_points(representatives, "representatives", dim=params.shape[1])
    eps = check_epsilon(epsilon)
    inside = within(params, reps, eps, norm, budget)  # (n, K), in chunks
    covered = inside.any(axis=1)
    n = params.shape[0]
    return Cover(
        representatives=reps.copy(),
        epsilon=eps,
        norm=check_norm(norm),
        memberships=[np.flatnonzero(inside[:, k]).tolist() for k in range(reps.shape[0])],
        uncovered=np.flatnonzero(~covered).tolist(),
        coverage=float(covered.sum() / n) if n else 0.0,
    )


@dataclass(frozen=True)
class Selection:
    """Which member serves a task, and whether the task lies inside the cover."""

    member: int  # index of the nearest representative
    distance: float  # distance from the task's parameters to that representative
    covered: bool  # distance <= epsilon; False means "out of cover", to be flagged, not hidden


def select_member(theta: np.ndarray, representatives: np.ndarray, epsilon: float, norm: Norm = "linf") -> Selection:
    """Map one task's parameters to the nearest member (ties go to the lowest index)."""
    reps = as_points(representatives, "representatives")
    vec = np.asarray(theta, dtype=np.float64) if _is_numeric(theta) else None
    if vec is None or vec.ndim != 1 or vec.shape[0] != reps.shape[1]:
        got = f"shape {vec.shape}" if vec is not None else _kind(theta)
        raise ValueError(f"task parameters must be a vector of length {reps.shape[1]}; got {got}")
    if not np.all(np.isfinite(vec)):
        raise ValueError("task parameters must be finite (no NaN or inf)")
    eps = check_epsilon(epsilon)
    dist = pairwise_distance(vec[None, :], reps, norm)[0]
    member = int(np.argmin(dist))
    return Selection(member=member, distance=float(dist[member]), covered=bool(dist[member] <= eps))


def _is_numeric(x: object) -> bool:
    """True if ``x`` converts to a numeric (not string/object) array."""
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError):
        return False
    return np.issubdtype(arr.dtype, np.number) and not np.issubdtype(arr.dtype, np.complexfloating)


def _kind(x: Any) -> str:
    """What a non-numeric theta is, for the refusal: its shape when numpy can tell one, else its type.

    A ragged list has no shape (numpy refuses to build it), so the message must not ask numpy for one.
    """
    try:
        return f"shape {np.shape(x)}, dtype {np.asarray(x).dtype}"
    except (TypeError, ValueError):
        return f"a ragged or non-numeric {type(x).__name__}"
