"""The baseline PACMAN must beat: KMeans++ centres (L2, what users would reach for), scored as a cover.

scikit-learn's KMeans minimises squared L2 distortion, not coverage; its centres are then judged
by the same epsilon-cover rule as every other method, under whichever norm is asked for.
"""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.cluster import KMeans
from sklearn.exceptions import ConvergenceWarning

from pacman_ros.committee.budget import Budget
from pacman_ros.committee.cover import Cover, Norm, as_points, check_epsilon, check_k, evaluate_cover


def kmeans_cover(
    params: np.ndarray, k: int, epsilon: float, norm: Norm = "linf", seed: int = 0, budget: Budget | None = None
) -> Cover:
    """KMeans++ (10 initialisations, scikit-learn defaults otherwise) centres, covering with ``norm``."""
    params = as_points(params)
    k = check_k(k, params.shape[0])
    check_epsilon(epsilon)
    with warnings.catch_warnings():
        # Fewer distinct points than k is legal here; the cover then simply has coincident members.
        warnings.simplefilter("ignore", ConvergenceWarning)
        model = KMeans(n_clusters=k, init="k-means++", n_init=10, random_state=seed).fit(params)
    return evaluate_cover(params, np.asarray(model.cluster_centers_, dtype=np.float64), epsilon, norm, budget)
