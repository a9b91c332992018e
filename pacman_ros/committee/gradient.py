"""Gradient-based coverage, for parameter spaces too large to enumerate (e.g. 3072-d text embeddings).

Free centres C (K, d) and assignment logits A (n, K) minimise the official PACMAN loss
    sum_i ReLU( sum_k softmax(A_i)_k * ||C_k - theta_i|| - epsilon )
with Adam. The loss is zero once every task's expected distance under its soft assignment is
within epsilon, so it drives tasks into balls without a combinatorial search. The hard coverage
(distance to the nearest centre) is tracked at every iteration of every restart, and the centres
with the best hard coverage seen are returned; memberships then follow by distance alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from pacman_ros.committee.cover import (Cover, Norm, as_points, check_epsilon, check_norm, evaluate_cover,
                                        pairwise_distance)  # fmt: skip
from pacman_ros.committee.gea import check_k


@dataclass
class GradientConfig:
    """Optimiser settings; the defaults are the official code's except ``restarts`` and ``threads``."""

    lr: float = 0.01  # Adam step size (official)
    max_iters: int = 10_000  # iteration cap (official)
    min_iters: int = 2_000  # the loss-change stop is only checked after this many iterations (official)
    tol: float = 1e-3  # stop a restart when its loss changes by less than this in one iteration (official)
    restarts: int = 8  # independent initialisations, run in turn; the best hard coverage wins
    threads: int = 1  # torch threads; the problem is small, so one thread avoids sync overhead (measured)


def gradient_cover(params: np.ndarray, k: int, epsilon: float, norm: Norm = "linf", seed: int = 0,
                   config: GradientConfig | None = None) -> Cover:  # fmt: skip
    """Optimise the official coverage loss from ``config.restarts`` seeds; return the best hard cover.

    Each restart starts from K distinct tasks drawn by k-means++-style seeding under ``norm``
    (far-apart tasks are likelier) with uniform assignments. Restarts run one after the other and
    stop as soon as one covers every task, since no cover can do better.
    """
    cfg = config or GradientConfig()
    params = as_points(params)
    n = params.shape[0]
    k = check_k(k, n)
    eps = check_epsilon(epsilon)
    check_norm(norm)
    rng = np.random.default_rng(seed)
    theta = torch.from_numpy(params)
    best_count, best = -1, params[:k]
    previous_threads = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    try:
        for _ in range(cfg.restarts):
            start = torch.from_numpy(params[_seed_indices(params, k, norm, rng)])
            count, centres = _optimise(theta, start, eps, norm, cfg)
            if count > best_count:
                best_count, best = count, centres
            if best_count == n:
                break
    finally:
        torch.set_num_threads(previous_threads)
    return evaluate_cover(params, best, eps, norm)


def _distances(centres: torch.Tensor, theta: torch.Tensor, norm: Norm) -> torch.Tensor:
    """(n, K) distances, differentiable in ``centres``.

    For L-inf only the arg-max coordinate of each (task, centre) pair carries gradient, so the
    maximum is located without autograd and just those n*K coordinates are gathered: the same
    gradient as autograd through the full (n, K, d) difference, several times faster in 3072-d.
    """
    if norm == "l2":
        return torch.linalg.vector_norm(centres[None, :, :] - theta[:, None, :], dim=-1)
    k, d = centres.shape
    with torch.no_grad():
        coord = (centres[None, :, :] - theta[:, None, :]).abs_().argmax(dim=-1)  # (n, K)
    picked = centres.reshape(-1)[coord + torch.arange(k)[None, :] * d]
    return (picked - theta[torch.arange(theta.shape[0])[:, None], coord]).abs()


def _optimise(theta: torch.Tensor, start: torch.Tensor, eps: float, norm: Norm,
              cfg: GradientConfig) -> tuple[int, np.ndarray]:  # fmt: skip
    """One Adam run from ``start`` (K, d); returns the best hard coverage count seen and its centres."""
    n, k = theta.shape[0], start.shape[0]
    centres = start.clone().requires_grad_(True)
    logits = torch.zeros(n, k, dtype=theta.dtype, requires_grad=True)
    opt = torch.optim.Adam([centres, logits], lr=cfg.lr)
    best_count, best = -1, start.numpy().copy()
    last = float("inf")
    for it in range(cfg.max_iters):
        dist = _distances(centres, theta, norm)
        count = int((dist.detach().min(dim=1).values <= eps).sum())  # hard coverage at these centres
        if count > best_count:
            best_count, best = count, centres.detach().numpy().copy()
        if best_count == n:
            break
        loss = torch.relu((torch.softmax(logits, dim=1) * dist).sum(dim=1) - eps).sum()  # the official loss
        value = float(loss.detach())
        if it >= cfg.min_iters and abs(value - last) < cfg.tol:
            break
        last = value
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    return best_count, best


def _seed_indices(params: np.ndarray, k: int, norm: Norm, rng: np.random.Generator) -> np.ndarray:
    """K distinct task indices, each drawn with probability proportional to squared distance to those chosen."""
    chosen = [int(rng.integers(params.shape[0]))]
    nearest = pairwise_distance(params, params[chosen], norm)[:, 0]
    for _ in range(1, k):
        weights = nearest**2
        weights[chosen] = 0.0
        if weights.sum() <= 0:  # all remaining tasks coincide with chosen ones: pick any unused index
            weights = np.ones_like(weights)
            weights[chosen] = 0.0
        nxt = int(rng.choice(params.shape[0], p=weights / weights.sum()))
        chosen.append(nxt)
        nearest = np.minimum(nearest, pairwise_distance(params, params[[nxt]], norm)[:, 0])
    return np.asarray(chosen)
