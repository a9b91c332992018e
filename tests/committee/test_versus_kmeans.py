"""Every method against the KMeans++ baseline on the same instances: PACMAN's covers must not lose.

GEA's greedy picks among the training tasks themselves. Without the recentre polish
(``recentre=False``) that is the one principled exception: where no task-centred cover can match
KMeans++'s free centres (checked exhaustively), plain GEA is held to the best task-centred cover
instead. With the polish (the default) its members move to free centres and GEA must win too.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from pacman_ros.committee import build_cover
from pacman_ros.committee.cover import pairwise_distance

INSTANCES = ["velocities_1d", "velocities_1d_fine", "uniform_2d", "blobs_2d", "directions_2d", "gaussian_3d"]


def best_task_centred(params: np.ndarray, k: int, eps: float) -> float:
    """Exhaustive best coverage of K balls centred on tasks (over the maximal candidate sets)."""
    covers = pairwise_distance(params, params) <= eps
    sets = {int("".join("1" if x else "0" for x in covers[:, j]), 2) for j in range(len(params))}
    maximal = [s for s in sets if not any(s != t and s | t == t for t in sets)]
    best = max(
        bin(int(np.bitwise_or.reduce(c))).count("1") for c in itertools.combinations(maximal, min(k, len(maximal)))
    )
    return best / len(params)


@pytest.mark.parametrize("name", INSTANCES)
def test_every_method_covers_at_least_as_much_as_kmeans(name: str, instances: dict) -> None:
    params, k, eps = instances[name]
    baseline = build_cover(params, k, eps, "kmeans").coverage
    got = {m: build_cover(params, k, eps, m).coverage for m in ("gia", "gea", "gradient")}
    plain = build_cover(params, k, eps, "gea", recentre=False).coverage
    print(
        f"\n{name}: KMeans++ {baseline:.3f} "
        + " ".join(f"{m} {c:.3f}" for m, c in got.items())
        + f" plain gea {plain:.3f}"
    )
    assert got["gia"] >= baseline
    assert got["gradient"] >= baseline
    assert got["gea"] >= max(baseline, plain)
    if plain < baseline:
        assert plain == best_task_centred(params, k, eps) < baseline
    assert got["gia"] >= plain  # GIA searches all of R^d, a superset of plain GEA's candidates


def test_gradient_beats_kmeans_on_the_phi3_embeddings(phi3_train: tuple[np.ndarray, list[str]]) -> None:
    params, _ = phi3_train
    baseline = build_cover(params, 3, 0.8, "kmeans").coverage
    assert build_cover(params, 3, 0.8, "gradient").coverage == 1.0 > baseline
    # No 3 task-centred balls cover more than 24 of the 30 tasks; plain GEA finds that optimum, and the
    # recentre polish (free centres) then covers all 30.
    plain = build_cover(params, 3, 0.8, "gea", recentre=False).coverage
    assert plain == best_task_centred(params, 3, 0.8) == 0.8 < baseline
    assert build_cover(params, 3, 0.8, "gea").coverage == 1.0
