"""GIA against brute force: exact greedy over every candidate point, and the (1 - 1/e) guarantee."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from pacman_ros.committee.gia import gia_cover, grid_size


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
        gia_cover(np.random.default_rng(0).normal(size=(5000, 2)), 3, 0.1)
    with pytest.raises(ValueError, match="gradient"):
        gia_cover(np.random.default_rng(0).normal(size=(50, 2)), 3, 0.1, max_candidates=100)


def test_gia_is_linf_only() -> None:
    with pytest.raises(ValueError, match="L-inf"):
        gia_cover(np.zeros((3, 1)), 1, 0.5, norm="l2")


@pytest.mark.parametrize("k", [0, 5, 1.5, True])
def test_gia_rejects_a_bad_k(k: object) -> None:
    with pytest.raises(ValueError, match="k must be"):
        gia_cover(np.zeros((4, 1)), k, 0.5)  # type: ignore[arg-type]
