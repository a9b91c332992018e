"""GIA's best point in d = 2 by a sweep over sorted coordinates, instead of counting the whole n^2 grid.

GIA's candidates are the grid points (x_a, y_b): x_a the a-th distinct lower edge theta_i - eps in x,
y_b the b-th in y. Task i covers a point when its box [lo_i, hi_i] contains it, which on the grid is an
integer rectangle: columns [c0_i, c1_i] x rows [r0_i, r1_i]. A pick is the first point in (a, b) order
with the highest weighted count: the point the grid count's argmax finds, found without the grid.

Why the sweep is exact:

- Only some lines need looking at. Moving a point down (or left) to the largest lower edge of a task
  that contains it, or to just past an excluded box that ends below it, loses no task and gains no
  exclusion. So the first maximum lies on a column c0_i, just past an excluded box or at column 0, and
  in that column on a row r0_j of a task active there, just past a box or at row 0. Looking at more
  grid points than those changes nothing: the first maximum stays the first maximum.
- Sorted by (lo_x, hi_x), both c0 and c1 are non-decreasing (rounding is monotone), so the tasks
  active in a column are one contiguous run [L, R). The sweep takes the candidate columns in blocks
  whose runs differ by at most ``cap`` tasks. Tasks active in every column of a block ("static") are
  summed once into a profile over the candidate rows; the few others ("dynamic", and excluded boxes)
  cut the rows into segments on which they are constant, so each (column, segment) scores
  ``profile maximum on the segment + dynamic sum``, read off a 2-D prefix sum (columns x segments).

Across calls the per-block answers are kept: a block none of whose tasks changed weight keeps its
answer (GIA's next pick only changes weights near the last one), and a block that cannot beat
``floor`` (its unit-weight maximum times the largest weight) is not counted. One block costs
O(window + cap^2) (window: tasks active in a column), against the grid's O(n^2) points for each pick.
Results never depend on ``cap``, the budget or the cache.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pacman_ros.committee.budget import Budget

Box = tuple[np.ndarray, np.ndarray]  # (lower corner, upper corner) of an axis-aligned box
_NONE = np.empty(0, dtype=np.int64)
_NO_BOXES = np.zeros((5, 0))  # excluded boxes as rows c0, c1, r0, r1, weight


@dataclass
class _Block:
    """Candidate columns [j0, j1) of a plan, with the index work that does not depend on the weights."""

    cols: np.ndarray  # the block's candidate columns (grid x indices)
    union: slice  # sorted positions of the tasks active in some column of the block
    static: slice  # of those, the tasks active in all of its columns
    dyn: np.ndarray  # the others' positions
    ex: np.ndarray  # excluded boxes (indices into the plan's boxes) that reach the block
    rows: np.ndarray | None = None  # candidate rows (grid y indices), filled on first use
    spans: tuple[np.ndarray, ...] | None = None  # static and dynamic spans in candidate-row / column space


class Sweep2D:
    """GIA's candidate search in d = 2 for the task boxes ``lo``, ``hi`` (n, 2), built once per cover."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, budget: Budget | None = None) -> None:
        if lo.ndim != 2 or lo.shape[1] != 2 or hi.shape != lo.shape:
            raise ValueError(f"Sweep2D needs (n, 2) task boxes; got {lo.shape} and {hi.shape}")
        self.budget = budget or Budget()
        self.gx, self.gy = np.unique(lo[:, 0]), np.unique(lo[:, 1])
        self.order = np.lexsort((hi[:, 0], lo[:, 0]))
        self.c0, self.c1 = _span(self.gx, lo[self.order, 0], hi[self.order, 0])
        self.r0, self.r1 = _span(self.gy, lo[self.order, 1], hi[self.order, 1])
        n = lo.shape[0]
        # Block size: the static profile (about a window of tasks) against the (cap/2 x 2 cap) prefix sum.
        window = float(np.mean(np.searchsorted(self.c0, self.c0, "right") - np.searchsorted(self.c1, self.c0, "left")))
        self.cap = int(np.clip(2.0 * np.sqrt(window), 16, min(512, np.sqrt(self.budget.chunk_bytes / 16.0))))
        self._room = self.budget.max_memory // 4 - 64.0 * n  # bytes left for the blocks' kept index arrays
        self._plan = self._blocks(np.zeros((4, 0), dtype=np.int64))
        self._values = np.full(len(self._plan), -np.inf)  # each block's best score under ``_weights``
        self._where = np.zeros((len(self._plan), 2), dtype=np.int64)  # and its first point there
        self._valid = np.zeros(len(self._plan), dtype=bool)
        self._weights: np.ndarray | None = None
        self._unit: np.ndarray | None = None  # each block's best count with every weight 1 (the bound)

    def best(self, weights: np.ndarray, exclude: list[Box] | None = None, floor: float = -np.inf) -> np.ndarray | None:
        """The first grid point (in (x, y) order) with the highest sum of ``weights`` over the tasks covering it.

        ``weights`` (n,) are non-negative integers. Points inside a box of ``exclude`` are not
        candidates. None when every point is excluded, or when no point scores more than ``floor``.
        """
        w = np.asarray(weights, dtype=np.int64)[self.order]
        if w.size and w.min() < 0:
            raise ValueError("Sweep2D.best needs non-negative weights")
        if exclude:
            return self._best_excluding(w, exclude, floor)
        if self._weights is not None:
            changed = np.flatnonzero(w != self._weights)
            for j, block in enumerate(self._plan):
                lo_at, hi_at = np.searchsorted(changed, [block.union.start, block.union.stop])
                self._valid[j] &= lo_at == hi_at
        self._weights = w
        w_max = float(w.max()) if w.size else 0.0
        if self._unit is None and floor > -np.inf:
            self._unit = np.array([self._score(b, np.ones_like(w), _NO_BOXES)[0] for b in self._plan])
        for j, block in enumerate(self._plan):
            if self._valid[j] or (self._unit is not None and self._unit[j] * w_max <= floor):
                continue
            self._values[j], *at = self._score(block, w, _NO_BOXES)
            self._where[j] = at
            self._valid[j] = True
            self.budget.check_time("GIA's sweep")
        if self._unit is None and w_max > 0 and np.all(w == w_max):  # the greedy's first pick: the bound for free
            self._unit = self._values / w_max
        shown = np.where(self._valid, self._values, -np.inf)
        j = int(np.argmax(shown))
        if not shown[j] > floor:
            return None
        return np.array([self.gx[self._where[j, 0]], self.gy[self._where[j, 1]]])

    def _best_excluding(self, w: np.ndarray, exclude: list[Box], floor: float) -> np.ndarray | None:
        """A fresh plan whose columns and rows include those just past each box (nothing kept across calls)."""
        spans = [(*_span(self.gx, b[0][:1], b[1][:1]), *_span(self.gy, b[0][1:], b[1][1:])) for b in exclude]
        ex = np.array([[int(s[t][0]) for s in spans] for t in range(4)], dtype=np.int64).reshape(4, -1)
        ex = ex[:, (ex[1] >= ex[0]) & (ex[3] >= ex[2])]  # boxes holding no grid point change nothing
        big = float(w.sum()) + 1.0  # one excluded box outweighs every task together
        boxes = np.vstack([ex, np.full((1, ex.shape[1]), -big)])
        best_val, best_at = -np.inf, (0, 0)
        for block in self._blocks(ex):
            val, a, b = self._score(block, w, boxes, keep=False)
            if val > best_val:
                best_val, best_at = val, (a, b)
            self.budget.check_time("GIA's sweep")
        if best_val < 0 or not best_val > floor:
            return None
        return np.array([self.gx[best_at[0]], self.gy[best_at[1]]])

    def _blocks(self, ex: np.ndarray) -> list[_Block]:
        """Cut the candidate columns (every c0, column 0, and just past each box in ``ex``) into blocks."""
        ex_c1 = ex[1]
        cols = np.unique(np.concatenate([[0], self.c0, ex_c1[ex_c1 + 1 < self.gx.size] + 1]))
        hi_run = np.searchsorted(self.c0, cols, "right")  # R: tasks with c0 <= column
        lo_run = np.searchsorted(self.c1, cols, "left")  # L: tasks with c1 < column have ended
        events = hi_run + lo_run
        out, j0 = [], 0
        while j0 < cols.size:
            j1 = max(j0 + 1, int(np.searchsorted(events, events[j0] + self.cap, "right")))
            start, stop = int(lo_run[j0]), int(hi_run[j1 - 1])
            s_lo, s_hi = int(lo_run[j1 - 1]), int(hi_run[j0])
            static = slice(s_lo, s_hi) if s_lo < s_hi else slice(0, 0)
            dyn = np.r_[start:s_lo, s_hi:stop] if s_lo < s_hi else np.arange(start, stop)
            reach = np.flatnonzero((ex[0] <= cols[j1 - 1]) & (ex[1] >= cols[j0]))
            out.append(_Block(cols[j0:j1], slice(start, stop), static, dyn, reach))
            j0 = j1
        return out

    def _index(self, block: _Block, ex: np.ndarray, keep: bool) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """The block's candidate rows and spans; with ``keep``, kept on the block while the memory allowance lasts."""
        if block.rows is not None and block.spans is not None:
            return block.rows, block.spans
        u = block.union
        extra = ex[3][ex[3] + 1 < self.gy.size] + 1 if ex.shape[1] else _NONE
        rows = np.unique(np.concatenate([[0], self.r0[u], extra]))
        st_s = np.searchsorted(rows, self.r0[block.static], "left")
        st_e = np.searchsorted(rows, self.r1[block.static], "right")
        e = ex[:, block.ex].astype(np.int64)
        d_s = np.searchsorted(rows, np.concatenate([self.r0[block.dyn], e[2]]), "left")
        d_e = np.searchsorted(rows, np.concatenate([self.r1[block.dyn], e[3]]), "right")
        d_a = np.searchsorted(block.cols, np.concatenate([self.c0[block.dyn], e[0]]), "left")
        d_b = np.searchsorted(block.cols, np.concatenate([self.c1[block.dyn], e[1]]), "right")
        cuts = np.unique(np.concatenate([[0, rows.size], d_s, d_e]))
        spans = tuple(
            x.astype(np.int32) for x in (st_s, st_e, d_a, d_b, np.searchsorted(cuts, d_s), np.searchsorted(cuts, d_e))
        ) + (cuts,)
        size = float(rows.nbytes + sum(s.nbytes for s in spans))
        if keep and size <= self._room:
            self._room -= size
            block.rows, block.spans = rows, spans
        return rows, spans

    def _score(self, block: _Block, w: np.ndarray, ex: np.ndarray, keep: bool = True) -> tuple[float, int, int]:
        """The block's best score and its first point (grid x index, grid y index); ``ex`` as in ``_NO_BOXES``."""
        rows, (st_s, st_e, d_a, d_b, g_s, g_e, cuts) = self._index(block, ex[:4].astype(np.int64), keep)
        m = rows.size
        ws = w[block.static].astype(np.float64)
        profile = np.cumsum(np.bincount(st_s, ws, m + 1) - np.bincount(st_e, ws, m + 1))[:m]
        seg_max = np.maximum.reduceat(profile, cuts[:-1])
        at_max = profile == np.repeat(seg_max, np.diff(cuts))
        seg_first = np.minimum.reduceat(np.where(at_max, np.arange(m), m), cuts[:-1])
        d_w = np.concatenate([w[block.dyn].astype(np.float64), ex[4, block.ex]])
        nb, width = block.cols.size, cuts.size
        d_a, d_b = d_a.astype(np.int64) * width, d_b.astype(np.int64) * width
        corners = np.concatenate([d_a + g_s, d_a + g_e, d_b + g_s, d_b + g_e])
        diff = np.bincount(corners, np.concatenate([d_w, -d_w, -d_w, d_w]), (nb + 1) * width)
        total = diff.reshape(nb + 1, width).cumsum(axis=0).cumsum(axis=1)[:nb, : width - 1] + seg_max
        flat = int(np.argmax(total))
        col, seg = divmod(flat, width - 1)
        return float(total.flat[flat]), int(block.cols[col]), int(rows[seg_first[seg]])


def _span(grid: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices [first, last] of the sorted ``grid`` values inside [lo, hi] (empty when last < first)."""
    return np.searchsorted(grid, lo, "left").astype(np.int64), np.searchsorted(grid, hi, "right").astype(np.int64) - 1
