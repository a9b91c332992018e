"""Choosing K and epsilon: smallest committee for a coverage target, tightest radius for a K."""

from __future__ import annotations

import numpy as np
import pytest

from pacman_ros.committee import build_cover
from pacman_ros.committee.choose import epsilon_candidates, smallest_epsilon, smallest_k


def test_smallest_k_is_minimal() -> None:
    params = np.random.default_rng(0).uniform(0, 3, (40, 1))
    k, cover = smallest_k(params, 0.3)
    assert cover.coverage == 1.0 and cover.k == k
    assert build_cover(params, k - 1, 0.3).coverage < 1.0
    k90, cover90 = smallest_k(params, 0.3, target=0.9)
    assert k90 <= k and cover90.coverage >= 0.9


def test_smallest_k_reports_when_the_target_is_out_of_reach() -> None:
    params = np.arange(10.0)[:, None]
    with pytest.raises(ValueError, match="no K <= 3"):
        smallest_k(params, 0.1, k_max=3)
    with pytest.raises(ValueError, match="target"):
        smallest_k(params, 0.1, target=1.5)


def test_smallest_epsilon_on_a_known_line() -> None:
    params = np.array([[0.0], [1.0], [2.0], [3.0]])
    eps, cover = smallest_epsilon(params, 2, "gia")  # centres 0.5 and 2.5
    assert eps == pytest.approx(0.5) and cover.coverage == 1.0
    eps_gea, _ = smallest_epsilon(params, 2, "gea", recentre=False)  # task-centred balls need the full gap
    assert eps_gea == pytest.approx(1.0)
    eps_gea, _ = smallest_epsilon(params, 2, "gea")  # recentred members move to the gaps' middles, as GIA's
    assert eps_gea == pytest.approx(0.5)


@pytest.mark.parametrize("method", ["gia", "gea"])
def test_smallest_epsilon_is_minimal_among_the_candidates(method: str) -> None:
    params = np.random.default_rng(1).uniform(0, 1, (25, 2))
    eps, cover = smallest_epsilon(params, 3, method)
    assert cover.coverage == 1.0 and cover.epsilon == eps
    candidates = epsilon_candidates(params)
    below = candidates[candidates < eps]
    assert below.size and build_cover(params, 3, float(below[-1]), method).coverage < 1.0


def test_boundary_tasks_survive_rounding() -> None:
    """At the critical radius a task sits exactly on the ball's edge; the slack keeps it inside."""
    params = np.array([[0.1, 0.7], [0.3, 0.2], [0.9, 0.4]])
    eps, cover = smallest_epsilon(params, 1, "gia")
    assert cover.coverage == 1.0
    assert eps == pytest.approx(0.4, rel=1e-8)  # half the widest coordinate range (0.1 .. 0.9)
