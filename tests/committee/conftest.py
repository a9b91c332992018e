"""Shared fixtures for the committee tests: the real Phi-3 embeddings and small random instances."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pacman_ros.tasks.metaworld_mt50 import PHI3_PATH


@pytest.fixture(scope="session")
def embeddings_path() -> Path:
    """The official Meta-World MT50 Phi-3 embeddings file, as the package ships it."""
    return PHI3_PATH


@pytest.fixture(scope="session")
def phi3_train(embeddings_path: Path) -> tuple[np.ndarray, list[str]]:
    """The 30 training tasks' 3072-d embeddings (float64) and their metaworld 3.x names."""
    with np.load(embeddings_path, allow_pickle=False) as npz:
        train = npz["split"] == "train"
        return npz["embeddings"][train].astype(np.float64), [str(x) for x in npz["names_v3"][train]]


@pytest.fixture(scope="session")
def instances() -> dict[str, tuple[np.ndarray, int, float]]:
    """Named (params, k, epsilon) instances: the shapes of task sets the committee meets in practice."""
    rng = np.random.default_rng(2025)
    blobs2 = rng.normal(size=(4, 2))[rng.integers(0, 4, 80)] * 3 + rng.normal(size=(80, 2)) * 0.4
    return {
        "velocities_1d": (rng.uniform(0.0, 3.0, (40, 1)), 3, 0.25),  # HalfCheetahVel-like targets
        "velocities_1d_fine": (rng.uniform(0.0, 3.0, (300, 1)), 5, 0.1),
        "uniform_2d": (rng.uniform(0.0, 1.0, (60, 2)), 4, 0.15),
        "blobs_2d": (blobs2, 4, 0.6),
        "directions_2d": (np.stack([np.cos(a := rng.uniform(0, 2 * np.pi, 50)), np.sin(a)], axis=1), 4, 0.35),
        "gaussian_3d": (rng.normal(size=(40, 3)), 4, 0.7),
    }
