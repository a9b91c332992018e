"""Gradient-based coverage, for parameter spaces too large to enumerate (e.g. 3072-d text embeddings).

Free centres C (K, d) and assignment logits A (n, K) minimise the official PACMAN loss
    sum_i ReLU( sum_k softmax(A_i)_k * ||C_k - theta_i|| - epsilon )
with Adam. The loss is zero once every task's expected distance under its soft assignment is
within epsilon, so it drives tasks into balls without a combinatorial search. The hard coverage
(distance to the nearest centre) of every restart is tracked at every iteration, and the centres
with the best hard coverage seen are returned; memberships then follow by distance alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from pacman_ros.committee.cover import (
    Cover,
    Norm,
    as_points,
    check_epsilon,
    check_norm,
    evaluate_cover,
    pairwise_distance,  # fmt: skip
)
from pacman_ros.committee.gea import check_k


@dataclass
class GradientConfig:
    """Optimiser settings; the defaults are the official code's except ``restarts`` and ``threads``."""

    lr: float = 0.01  # Adam step size (official)
    max_iters: int = 10_000  # iteration cap (official)
    min_iters: int = 2_000  # the loss-change stop is only checked after this many iterations (official)
    tol: float = 1e-3  # stop a restart when its loss changes by less than this in one iteration (official)
    restarts: int = 8  # independent initialisations, optimised as one batch; the best hard coverage wins
    threads: int = 1  # torch threads; the problem is small, so one thread avoids sync overhead (measured)


def gradient_cover(params: np.ndarray, k: int, epsilon: float, norm: Norm = "linf", seed: int = 0,
                   config: GradientConfig | None = None) -> Cover:  # fmt: skip
    """Optimise the official coverage loss from ``config.restarts`` seeds; return the best hard cover.

    Each restart starts from K distinct tasks drawn by k-means++-style seeding under ``norm``
    (far-apart tasks are likelier) with uniform assignments. All restarts run as one batch (Adam is
    elementwise, so batching changes nothing for any one of them); a restart stops by the official
    rule, and everything stops as soon as one restart covers every task, since nothing can do better.
    """
    cfg = config or GradientConfig()
    params = as_points(params)
    k = check_k(k, params.shape[0])
    eps = check_epsilon(epsilon)
    check_norm(norm)
    rng = np.random.default_rng(seed)
    starts = np.stack([params[_seed_indices(params, k, norm, rng)] for _ in range(cfg.restarts)])
    previous_threads = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    try:
        best = _optimise(torch.from_numpy(params), torch.from_numpy(starts), eps, norm, cfg)
    finally:
        torch.set_num_threads(previous_threads)
    return evaluate_cover(params, best, eps, norm)


def _distances(centres: torch.Tensor, theta: torch.Tensor, norm: Norm) -> torch.Tensor:
    """(R, n, K) distances from every task to every centre of every restart, differentiable in ``centres`` (R, K, d).

    For L-inf only the arg-max coordinate of each (task, centre) pair carries gradient, so the
    maximum is located without autograd and just those R*n*K coordinates are gathered: the same
    gradient as autograd through the full (R, n, K, d) difference, several times faster in 3072-d.
    """
    diff = centres[:, None, :, :] - theta[None, :, None, :]
    if norm == "l2":
        return torch.linalg.vector_norm(diff, dim=-1)
    r, k, d = centres.shape
    with torch.no_grad():
        coord = diff.abs_().argmax(dim=-1)  # (R, n, K); diff is no longer needed after this
    offsets = (torch.arange(r)[:, None, None] * k + torch.arange(k)[None, None, :]) * d
    picked = centres.reshape(-1)[coord + offsets]
    return (picked - theta[torch.arange(theta.shape[0])[None, :, None], coord]).abs()


def _optimise(theta: torch.Tensor, starts: torch.Tensor, eps: float, norm: Norm, cfg: GradientConfig) -> np.ndarray:
    """Batched Adam from ``starts`` (R, K, d); returns the (K, d) centres with the best hard coverage seen."""
    r, k, _ = starts.shape
    n = theta.shape[0]
    centres = starts.clone().requires_grad_(True)
    logits = torch.zeros(r, n, k, dtype=theta.dtype, requires_grad=True)
    opt = torch.optim.Adam([centres, logits], lr=cfg.lr)
    active = torch.ones(r, dtype=torch.bool)  # restarts not yet stopped by the official rule
    last = torch.full((r,), float("inf"), dtype=theta.dtype)
    best_count, best = -1, starts[0].numpy().copy()
    for it in range(cfg.max_iters):
        dist = _distances(centres, theta, norm)
        with torch.no_grad():
            counts = (dist.min(dim=2).values <= eps).sum(dim=1).masked_fill(~active, -1)  # hard coverage now
            top = int(counts.argmax())
            if int(counts[top]) > best_count:
                best_count, best = int(counts[top]), centres[top].numpy().copy()
            if best_count == n:
                break
        loss = torch.relu((torch.softmax(logits, dim=2) * dist).sum(dim=2) - eps).sum(dim=1)  # (R,) official loss
        with torch.no_grad():
            if it >= cfg.min_iters:
                active &= (loss - last).abs() >= cfg.tol
                if not active.any():
                    break
            last = loss.detach().clone()
        opt.zero_grad(set_to_none=True)
        loss[active].sum().backward()
        opt.step()
    return best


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
