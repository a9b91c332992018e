"""Gradient-based coverage on the official 3072-d Phi-3 embeddings and on small instances."""

from __future__ import annotations

import time

import numpy as np
import pytest
import torch

from pacman_ros.committee.gradient import GradientConfig, _distances, gradient_cover
from pacman_ros.committee.kmeans import kmeans_cover


def test_gradient_covers_all_30_training_tasks_like_the_official_code(phi3_train: tuple[np.ndarray, list[str]]) -> None:
    params, names = phi3_train
    assert params.shape == (30, 3072)
    start = time.perf_counter()
    cover = gradient_cover(params, 3, 0.8, "linf", seed=0)
    seconds = time.perf_counter() - start
    baseline = kmeans_cover(params, 3, 0.8, "linf", seed=0)
    print(
        f"\ngradient K=3 eps=0.8 linf: coverage {cover.coverage:.3f} in {seconds:.2f}s, "
        f"cluster sizes {[len(m) for m in cover.memberships]}; KMeans++ {baseline.coverage:.3f}"
    )
    assert cover.coverage == 1.0 and cover.uncovered == []
    assert sorted(set().union(*cover.memberships)) == list(range(30))
    assert cover.coverage >= baseline.coverage


def test_gradient_is_reproducible_from_its_seed() -> None:
    params = np.random.default_rng(0).normal(size=(25, 6))
    cfg = GradientConfig(max_iters=300, min_iters=100, restarts=2)
    a = gradient_cover(params, 3, 1.0, seed=5, config=cfg)
    b = gradient_cover(params, 3, 1.0, seed=5, config=cfg)
    np.testing.assert_array_equal(a.representatives, b.representatives)


def test_gradient_handles_l2() -> None:
    rng = np.random.default_rng(1)
    params = rng.normal(size=(3, 5))[rng.integers(0, 3, 45)] * 4 + rng.normal(size=(45, 5)) * 0.3
    cover = gradient_cover(params, 3, 1.5, "l2", config=GradientConfig(max_iters=1500, min_iters=500, restarts=3))
    assert cover.norm == "l2" and cover.coverage >= kmeans_cover(params, 3, 1.5, "l2").coverage


def test_linf_shortcut_has_the_gradient_of_the_full_maximum() -> None:
    """Gathering the arg-max coordinate gives the same values and gradient as autograd through amax."""
    gen = torch.Generator().manual_seed(0)
    theta = torch.randn(9, 40, generator=gen, dtype=torch.float64)
    centres = torch.randn(2, 3, 40, generator=gen, dtype=torch.float64, requires_grad=True)  # 2 restarts, K=3
    weights = torch.rand(2, 9, 3, generator=gen, dtype=torch.float64)
    fast = _distances(centres, theta, "linf")
    (grad_fast,) = torch.autograd.grad((fast * weights).sum(), centres)
    full = (centres[:, None] - theta[None, :, None]).abs().amax(dim=-1)
    (grad_full,) = torch.autograd.grad((full * weights).sum(), centres)
    torch.testing.assert_close(fast, full)
    torch.testing.assert_close(grad_fast, grad_full)


def test_gradient_leaves_the_torch_thread_setting_alone() -> None:
    before = torch.get_num_threads()
    gradient_cover(
        np.random.default_rng(0).normal(size=(6, 2)), 2, 0.5, config=GradientConfig(max_iters=20, restarts=1, threads=1)
    )
    assert torch.get_num_threads() == before


def test_gradient_rejects_a_bad_k() -> None:
    with pytest.raises(ValueError, match="k must be"):
        gradient_cover(np.zeros((3, 2)), 4, 0.5)
