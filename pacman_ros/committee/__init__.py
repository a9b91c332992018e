"""Committee construction: epsilon-parameter covers, the methods that build them, committee manifests.

No ROS here (a ground package). ``build_cover`` is the one entry point the tools use; each method lives in its own
file (gia.py, gea.py, gradient.py, kmeans.py), and cover.py defines what "covered" means for all.
"""

from __future__ import annotations

import numpy as np

from pacman_ros.committee.budget import Budget
from pacman_ros.committee.cover import Cover, Norm, Selection, evaluate_cover, pairwise_distance, select_member

KMEANS = "kmeans"  # the KMeans++ baseline, the method the covers are measured against
METHODS = ("gia", "gea", "gradient", KMEANS)  # what build_cover takes


def build_cover(
    params: np.ndarray,
    k: int,
    epsilon: float,
    method: str = "gia",
    norm: Norm = "linf",
    seed: int = 0,
    budget: Budget | None = None,
    progress: bool = False,
    candidates: int | None = None,
    device: str = "cpu",
    recentre: bool = True,
) -> Cover:
    """K representatives for the tasks ``params`` (n, d) chosen by ``method``, scored as an epsilon-cover.

    gia: exact greedy over R^d (L-inf, low d); gea: greedy over the tasks themselves; gradient: the
    official loss with Adam (any d); kmeans: the KMeans++ baseline. ``seed`` matters for gradient and kmeans
    (and gea's sampled ``candidates``); ``budget`` bounds memory and time; ``device`` is gradient's.
    ``recentre`` (gea and gradient, L-inf) polishes the members with ``recentre.recentre_members``.
    """
    # Imported here, not with the package: the nodes read manifests through it and must not pay for
    # torch (gradient) and scikit-learn (kmeans) at start-up (about 250 MB and a second per process).
    if method == "gia":
        from pacman_ros.committee.gia import gia_cover

        return gia_cover(params, k, epsilon, norm, budget=budget)
    if method == "gea":
        from pacman_ros.committee.gea import gea_cover

        return gea_cover(
            params,
            k,
            epsilon,
            norm,
            candidates=candidates,
            seed=seed,
            budget=budget,
            progress=progress,
            recentre=recentre,
        )
    if method == "gradient":
        from pacman_ros.committee.gradient import GradientConfig, gradient_cover

        config = GradientConfig(device=device, recentre=recentre)
        return gradient_cover(params, k, epsilon, norm, seed=seed, config=config, budget=budget, progress=progress)
    if method == KMEANS:
        from pacman_ros.committee.kmeans import kmeans_cover

        return kmeans_cover(params, k, epsilon, norm, seed=seed, budget=budget)
    raise ValueError(f"method must be one of {', '.join(METHODS)}; got {method!r}")


__all__ = [
    "KMEANS",
    "METHODS",
    "Cover",
    "Norm",
    "Selection",
    "build_cover",
    "evaluate_cover",
    "pairwise_distance",
    "select_member",
]
