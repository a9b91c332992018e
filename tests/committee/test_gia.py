"""GIA against brute force: exact greedy over every candidate point, and the (1 - 1/e) guarantee.

In d = 2 GIA sweeps sorted coordinates instead of counting the grid; the sweep must make the grid's
picks exactly (same representatives, same memberships), ties and the all-covered case included.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from pacman_ros.committee.budget import Budget
from pacman_ros.committee.gia import gia_cover, grid_size
from pacman_ros.committee.gia_sweep import Sweep2D


def brute_force_sets(params: np.ndarray, eps: float) -> list[frozenset[int]]:
    """Covered set of every point of the full candidate grid, one point at a time, in grid order."""
    lo, hi = params - eps, params + eps
    axes = [sorted(set(lo[:, t])) for t in range(params.shape[1])]
    sets = []
    for point in itertools.product(*axes):
        p = np.array(point)
        sets.append(frozenset(i for i in range(len(params)) if np.all(lo[i] <= p) and np.all(p <= hi[i])))
    return sets


def brute_force_greedy(sets: list[frozenset[int]], k: int) -> tuple[set[int], list[int]]:
    """Plain greedy max coverage over explicit sets: covered tasks and the gain of each pick."""
    covered: set[int] = set()
    gains = []
    for _ in range(k):
        best = max(sets, key=lambda s: (len(s - covered), len(s)))
        gains.append(len(best - covered))
        covered |= best
    return covered, gains


def exhaustive_best(sets: list[frozenset[int]], k: int) -> int:
    """The best K-cover over the candidate points (deduplicated sets), by trying every combination."""
    distinct = sorted(set(sets), key=len, reverse=True)
    maximal = [s for s in distinct if not any(s < t for t in distinct)]
    return max(len(frozenset().union(*combo)) for combo in itertools.combinations(maximal, min(k, len(maximal))))


def random_instances(count: int) -> list[tuple[np.ndarray, int, float]]:
    rng = np.random.default_rng(7)
    out = []
    for _ in range(count):
        d = int(rng.integers(1, 3))
        n = int(rng.integers(2, 13))
        out.append((rng.uniform(0.0, 1.0, (n, d)), int(rng.integers(1, min(n, 4) + 1)), float(rng.uniform(0.05, 0.4))))
    return out


@pytest.mark.parametrize(("params", "k", "eps"), random_instances(40))
def test_gia_greedy_equals_brute_force_greedy_and_beats_one_minus_one_over_e(
    params: np.ndarray, k: int, eps: float
) -> None:
    sets = brute_force_sets(params, eps)
    covered, gains = brute_force_greedy(sets, k)
    greedy = gia_cover(params, k, eps, refine=False)
    assert greedy.covered == len(covered)
    # Step by step: each GIA pick gains exactly the best any candidate point could have gained.
    done: set[int] = set()
    for members, gain in zip(greedy.memberships, gains):
        if gain == 0:
            break
        assert len(set(members) - done) == gain
        done |= set(members)
    best = exhaustive_best(sets, k)
    assert greedy.covered >= (1 - 1 / math.e) * best
    refined = gia_cover(params, k, eps)
    assert greedy.covered <= refined.covered <= best


def test_gia_matches_greedy_over_the_explicit_candidate_matrix_at_scale() -> None:
    """n=150 in 2-D (22,500 candidate points): GIA's factorised count against an explicit matrix."""
    rng = np.random.default_rng(3)
    params, eps, k = rng.uniform(0, 1, (150, 2)), 0.1, 5
    lo, hi = params - eps, params + eps
    gx, gy = np.meshgrid(np.unique(lo[:, 0]), np.unique(lo[:, 1]), indexing="ij")
    points = np.stack([gx.ravel(), gy.ravel()], axis=1)
    matrix = np.all((lo[:, None, :] <= points[None]) & (points[None] <= hi[:, None, :]), axis=2)  # tasks x points
    covered = np.zeros(len(params), dtype=bool)
    for _ in range(k):
        covered |= matrix[:, int(np.argmax(matrix[~covered].sum(axis=0)))]
    cover = gia_cover(params, k, eps, refine=False)
    assert cover.covered == covered.sum()
    assert len({tuple(r) for r in cover.representatives}) == k


def test_all_members_are_distinct_when_fewer_suffice() -> None:
    params = np.array([[0.0], [0.1], [0.2], [3.0]])
    cover = gia_cover(params, 4, 1.0)
    assert cover.coverage == 1.0
    assert len({float(r[0]) for r in cover.representatives}) == 4


def test_gia_finds_free_centres_gea_cannot() -> None:
    """Two tasks 2*eps apart: one centre between them covers both; no task-centred ball does."""
    params = np.array([[0.0, 0.0], [1.0, 1.0]])
    assert gia_cover(params, 1, 0.5).coverage == 1.0
    np.testing.assert_allclose(gia_cover(params, 1, 0.5).representatives, [[0.5, 0.5]])


def test_gia_refuses_large_grids_and_names_the_gradient_method() -> None:
    params = np.random.default_rng(0).normal(size=(30, 3072))
    assert grid_size(params, 0.8) > 10**100
    with pytest.raises(ValueError, match="gradient"):
        gia_cover(params, 3, 0.8)
    with pytest.raises(ValueError, match="gradient"):
        gia_cover(np.random.default_rng(0).normal(size=(400, 3)), 3, 0.1)
    with pytest.raises(ValueError, match="gradient"):
        gia_cover(np.random.default_rng(0).normal(size=(50, 2)), 3, 0.1, max_candidates=100, search="grid")


def sweep_instances() -> list[tuple[np.ndarray, int, float]]:
    """Small d = 2 instances: uniform, on a coarse lattice (ties, duplicates), clustered; K up to n."""
    out = []
    for seed in range(24):
        rng = np.random.default_rng(100 + seed)
        n = int(rng.integers(1, 40))
        kind = seed % 3
        if kind == 0:
            params = rng.uniform(0.0, 1.0, (n, 2))
        elif kind == 1:
            params = rng.integers(0, 5, (n, 2)) / 4.0
        else:
            params = rng.normal(size=(3, 2))[rng.integers(0, 3, n)] + rng.normal(size=(n, 2)) * 0.1
        out.append((params, int(rng.integers(1, n + 1)), float(rng.choice([0.05, 0.125, 0.25, 0.5]))))
    return out


@pytest.mark.parametrize(("params", "k", "eps"), sweep_instances())
@pytest.mark.parametrize("refine", [False, True])
def test_the_sweep_makes_the_grid_picks(params: np.ndarray, k: int, eps: float, refine: bool) -> None:
    def run(search: str, budget: Budget | None = None) -> object:
        try:
            cover = gia_cover(params, k, eps, refine=refine, search=search, budget=budget)
        except ValueError as err:  # more members than distinct covers: both must say so
            return str(err)
        return cover.representatives.tolist(), cover.memberships

    assert run("sweep") == run("grid") == run("sweep", Budget(max_memory=1 << 20))


def test_the_sweep_makes_the_grid_picks_on_larger_instances() -> None:
    rng = np.random.default_rng(5)
    for params in (rng.uniform(0, 1, (400, 2)), rng.integers(0, 12, (400, 2)) / 11.0):
        for k, eps in ((6, 0.05), (4, 0.2)):
            grid, sweep = gia_cover(params, k, eps, search="grid"), gia_cover(params, k, eps)
            np.testing.assert_array_equal(sweep.representatives, grid.representatives)
            assert sweep.memberships == grid.memberships


@pytest.mark.parametrize("seed", range(6))
def test_sweep_best_is_the_first_maximum_of_the_grid(seed: int) -> None:
    """Sweep2D.best on its own: random weights, excluded boxes and a floor, against the explicit grid."""
    rng = np.random.default_rng(seed)
    n, eps = int(rng.integers(2, 30)), 0.15
    params = rng.integers(0, 8, (n, 2)) / 7.0 if seed % 2 else rng.uniform(0, 1, (n, 2))
    lo, hi = params - eps, params + eps
    gx, gy = np.unique(lo[:, 0]), np.unique(lo[:, 1])
    points = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1).reshape(-1, 2)  # grid order: x, then y
    inside = np.all((lo[None] <= points[:, None]) & (points[:, None] <= hi[None]), axis=2)
    sweep = Sweep2D(lo, hi)
    for _ in range(4):
        weights = rng.integers(0, 5, n)
        weights[rng.integers(n)] += 1
        score = inside.astype(np.int64) @ weights
        got = sweep.best(weights)
        np.testing.assert_array_equal(got, points[int(np.argmax(score))])
        assert sweep.best(weights, floor=float(score.max())) is None
        np.testing.assert_array_equal(sweep.best(weights, floor=float(score.max()) - 0.5), got)
        boxes = [(p - rng.uniform(0, 0.3, 2), p + rng.uniform(0, 0.3, 2)) for p in rng.uniform(0, 1, (2, 2))]
        out = np.zeros(len(points), dtype=bool)
        for b_lo, b_hi in boxes:
            out |= np.all((b_lo <= points) & (points <= b_hi), axis=1)
        excluded = np.where(out, -1, score)
        got = sweep.best(weights, boxes)
        if excluded.max() < 0:
            assert got is None
        else:
            np.testing.assert_array_equal(got, points[int(np.argmax(excluded))])
    with pytest.raises(ValueError, match="non-negative"):
        sweep.best(-np.ones(n, dtype=np.int64))


def test_gia_in_2d_runs_where_the_grid_was_refused() -> None:
    """20,000 tasks in d = 2: about 4 * 10^8 grid points, over max_candidates; the sweep needs no grid."""
    params = np.random.default_rng(0).uniform(0, 1, (20_000, 2))
    assert grid_size(params, 0.05) > 20_000_000
    with pytest.raises(ValueError, match="gradient"):
        gia_cover(params, 4, 0.05, search="grid")
    cover = gia_cover(params, 4, 0.05)
    assert cover.k == 4 and cover.coverage > 0.04


def test_the_sweep_is_for_d_2_only() -> None:
    with pytest.raises(ValueError, match="d = 2"):
        gia_cover(np.zeros((3, 1)), 1, 0.5, search="sweep")
    with pytest.raises(ValueError, match="search must be"):
        gia_cover(np.zeros((3, 2)), 1, 0.5, search="fast")


def test_gia_is_linf_only() -> None:
    with pytest.raises(ValueError, match="L-inf"):
        gia_cover(np.zeros((3, 1)), 1, 0.5, norm="l2")


@pytest.mark.parametrize("k", [0, 5, 1.5, True])
def test_gia_rejects_a_bad_k(k: object) -> None:
    with pytest.raises(ValueError, match="k must be"):
        gia_cover(np.zeros((4, 1)), k, 0.5)  # type: ignore[arg-type]
