"""GEA: greedy max coverage over a coverage matrix, from parameters or from evaluated returns."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from pacman_ros.committee.gea import gea_cover, greedy_max_coverage, refine_picks


def test_greedy_takes_the_largest_new_coverage_each_time() -> None:
    covers = np.array(
        [
            [1, 0, 0, 1],
            [1, 0, 0, 0],
            [1, 1, 0, 0],
            [0, 1, 0, 0],
            [0, 1, 1, 0],
            [0, 0, 1, 0],
        ],
        dtype=bool,
    )
    assert greedy_max_coverage(covers, 1) == [0]  # 3 tasks; ties with column 1 go to the lower index
    assert greedy_max_coverage(covers, 2) == [0, 1]  # 2 new tasks each for columns 1 and 2: more in total wins
    assert greedy_max_coverage(covers, 3) == [0, 1, 2]


def test_greedy_picks_stay_distinct_after_full_coverage() -> None:
    covers = np.array([[1, 1, 0], [1, 0, 1]], dtype=bool)
    picks = greedy_max_coverage(covers, 3)
    assert picks[0] == 0 and sorted(picks) == [0, 1, 2]


def test_local_search_repairs_a_greedy_trap() -> None:
    """The textbook trap: greedy takes the big middle set, two side sets would cover everything."""
    covers = np.zeros((8, 3), dtype=bool)
    covers[[0, 1, 2, 3], 0] = True  # left
    covers[[4, 5, 6, 7], 1] = True  # right
    covers[[1, 2, 3, 4, 5, 6], 2] = True  # middle, largest
    greedy = greedy_max_coverage(covers, 2)
    assert greedy[0] == 2 and covers[:, greedy].any(axis=1).sum() == 7
    refined = refine_picks(covers, greedy)
    assert covers[:, refined].any(axis=1).all()


@pytest.mark.parametrize("seed", range(10))
def test_gea_reaches_one_minus_one_over_e_of_the_best_task_centred_cover(seed: int) -> None:
    rng = np.random.default_rng(seed)
    params, k, eps = rng.uniform(0, 1, (10, 2)), 3, 0.2
    covers = np.all(np.abs(params[:, None] - params[None]) <= eps, axis=2)
    best = max(covers[:, list(c)].any(axis=1).sum() for c in itertools.combinations(range(10), k))
    plain = gea_cover(params, k, eps, refine=False, recentre=False)
    assert plain.covered >= (1 - 1 / math.e) * best
    refined = gea_cover(params, k, eps, recentre=False)
    assert plain.covered <= refined.covered <= best
    assert {tuple(r) for r in refined.representatives} <= {tuple(p) for p in params}
    assert gea_cover(params, k, eps).covered >= refined.covered  # the recentre polish (free centres) never loses


@pytest.mark.parametrize(
    ("covers", "k", "match"),
    [
        (np.ones((3, 2), dtype=int), 1, "boolean"),
        (np.ones(3, dtype=bool), 1, "2-D"),
        (np.ones((3, 2), dtype=bool), 3, "between 1 and the number of candidates"),
        (np.ones((3, 2), dtype=bool), 0, "between 1"),
    ],
)
def test_greedy_rejects_bad_input(covers: np.ndarray, k: int, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        greedy_max_coverage(covers, k)
