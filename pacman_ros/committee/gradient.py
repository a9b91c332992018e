"""Gradient-based coverage, for parameter spaces too large to enumerate (e.g. 3072-d text embeddings).

Free centres C (K, d) and assignment logits A (n, K) minimise the official PACMAN loss
    sum_i ReLU( sum_k softmax(A_i)_k * ||C_k - theta_i|| - epsilon )
with Adam. The loss is zero once every task's expected distance under its soft assignment is
within epsilon, so it drives tasks into balls without a combinatorial search. The hard coverage
(distance to the nearest centre) of every restart is tracked at every iteration, and the centres
with the best hard coverage seen are returned; memberships then follow by distance alone.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from tqdm import tqdm

from pacman_ros.committee.budget import Budget
from pacman_ros.committee.cover import (
    Cover,
    Norm,
    as_points,
    check_epsilon,
    check_k,
    check_norm,
    evaluate_cover,
    pairwise_distance,
    within,
)
from pacman_ros.committee.recentre import recentre_members

if TYPE_CHECKING:
    import torch


@dataclass
class GradientConfig:
    """Optimiser settings; the defaults are the official code's except ``restarts`` and ``threads``."""

    lr: float = 0.01  # Adam step size (official)
    max_iters: int = 10_000  # iteration cap (official)
    min_iters: int = 2_000  # the loss-change stop is only checked after this many iterations (official)
    tol: float = 1e-3  # stop a restart when its loss changes by less than this in one iteration (official)
    restarts: int = 8  # independent initialisations, optimised as one batch; the best hard coverage wins
    threads: int = 1  # torch threads; the problem is small, so one thread avoids sync overhead (measured)
    batch_size: int = 4096  # more tasks than this: minibatch steps, and seeding from a sample of this many
    minibatch: int = 256  # tasks per minibatch step (fewer if the budget asks)
    eval_every: int = 100  # minibatch: iterations between two hard-coverage checks on the full set
    patience: int = 5  # minibatch: stop after this many checks without a better full-set coverage
    device: str = "cpu"  # torch device of the optimisation ("cuda" on a GPU machine)
    recentre: bool = True  # polish the best centres with recentre_members (L-inf; never lowers coverage)


def gradient_cover(
    params: np.ndarray,
    k: int,
    epsilon: float,
    norm: Norm = "linf",
    seed: int = 0,
    config: GradientConfig | None = None,
    budget: Budget | None = None,
    progress: bool = False,
) -> Cover:
    """Optimise the official coverage loss from ``config.restarts`` seeds; return the best hard cover.

    Each restart starts from K distinct tasks drawn by k-means++-style seeding under ``norm``
    (far-apart tasks are likelier) with uniform assignments. All restarts run as one batch (Adam is
    elementwise, so batching changes nothing for any one of them); a restart stops by the official
    rule, and everything stops as soon as one restart covers every task, since nothing can do better.
    With more than ``config.batch_size`` tasks each step sees a random minibatch instead (``_minibatch``).
    Unless ``config.recentre`` is off, the best centres are then polished by ``recentre_members`` (L-inf):
    stranded members move to the tasks the others miss, and coverage never falls.
    """
    import torch  # lazily: reading a manifest (every node) must not load torch

    cfg = config or GradientConfig()
    params = as_points(params)
    k = check_k(k, params.shape[0])
    eps = check_epsilon(epsilon)
    check_norm(norm)
    budget = budget or Budget()
    rng = np.random.default_rng(seed)
    large = params.shape[0] > cfg.batch_size
    # Seeding looks at a uniform sample of the tasks when there are many: K passes over all of them per restart
    # cost more than the rest.
    pool = np.sort(rng.choice(params.shape[0], cfg.batch_size, replace=False)) if large else np.arange(params.shape[0])
    starts = np.stack([params[pool[_seed_indices(params[pool], k, norm, rng)]] for _ in range(cfg.restarts)])
    previous_threads = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    try:
        if large:
            best = _minibatch(params, starts, eps, norm, cfg, budget, seed, progress)
        else:
            best = _optimise(torch.from_numpy(params), torch.from_numpy(starts), eps, norm, cfg)
    finally:
        torch.set_num_threads(previous_threads)
    if cfg.recentre:
        best = recentre_members(params, best, eps, norm, seed, budget)
    return evaluate_cover(params, best, eps, norm, budget)


def _distances(centres: torch.Tensor, theta: torch.Tensor, norm: Norm) -> torch.Tensor:
    """(R, n, K) distances from every task to every centre of every restart, differentiable in ``centres`` (R, K, d).

    For L-inf only the arg-max coordinate of each (task, centre) pair carries gradient, so the
    maximum is located without autograd and just those R*n*K coordinates are gathered: the same
    gradient as autograd through the full (R, n, K, d) difference, several times faster in 3072-d.
    """
    import torch  # lazily: reading a manifest (every node) must not load torch

    diff = centres[:, None, :, :] - theta[None, :, None, :]
    if norm == "l2":
        return torch.linalg.vector_norm(diff, dim=-1)
    r, k, d = centres.shape
    with torch.no_grad():
        # max(dim).indices: the first arg-max, as argmax gives, at under half its cost (torch 2.13, CPU)
        coord = diff.abs_().max(dim=-1).indices  # (R, n, K); diff is no longer needed after this
    dev = centres.device
    offsets = (torch.arange(r, device=dev)[:, None, None] * k + torch.arange(k, device=dev)[None, None, :]) * d
    picked = centres.reshape(-1)[coord + offsets]
    return (picked - theta[torch.arange(theta.shape[0], device=dev)[None, :, None], coord]).abs()


def _optimise(theta: torch.Tensor, starts: torch.Tensor, eps: float, norm: Norm, cfg: GradientConfig) -> np.ndarray:
    """Batched Adam from ``starts`` (R, K, d); returns the (K, d) centres with the best hard coverage seen."""
    import torch  # lazily: reading a manifest (every node) must not load torch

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


def _minibatch(
    params: np.ndarray,
    starts: np.ndarray,
    eps: float,
    norm: Norm,
    cfg: GradientConfig,
    budget: Budget,
    seed: int,
    progress: bool,
) -> np.ndarray:
    """Batched Adam on minibatches of tasks; returns the (K, d) centres with the best full-set hard coverage.

    Each step draws ``minibatch`` tasks (fewer if the (R, B, K, d) differences would not fit the
    budget) and takes the official loss, averaged over them. Every task's assignment logits stay, but
    only the drawn rows are updated (lazy Adam, as SparseAdam does). The loss of one minibatch is too
    noisy for the official stop rule, so every ``eval_every`` steps the hard coverage of every
    restart is counted on all tasks (exactly, in chunks); the best centres seen win, and the run
    stops at full coverage or after ``patience`` checks without a better one (``max_iters`` at most).
    """
    import torch  # lazily: reading a manifest (every node) must not load torch

    r, k, d = starts.shape
    n = params.shape[0]
    dev = torch.device(cfg.device)
    budget.require(
        3 * 4.0 * n * r * k,
        f"assignment logits and Adam state for {n:,} tasks x {r} restarts x K={k}",
        "use fewer restarts or tasks, or raise --max-memory",
    )
    pair_bytes = 4.0 * r * k * d * 3  # float32 differences, their absolute values and the arg-max, per task
    batch = int(min(cfg.minibatch, n, max(1, budget.max_memory // 2 // pair_bytes)))
    theta = torch.from_numpy(params).to(dev, torch.float32)
    centres = torch.from_numpy(starts).to(dev, torch.float32).requires_grad_(True)
    logits = torch.nn.Embedding(n, r * k, sparse=True, device=dev, dtype=torch.float32)
    torch.nn.init.zeros_(logits.weight)
    opt_c = torch.optim.Adam([centres], lr=cfg.lr)
    # A task's logits see a step only when it is drawn, once per n / batch steps: scale their step size so that
    # they move per epoch as far as they would under full-batch Adam at lr.
    opt_a = torch.optim.SparseAdam(list(logits.parameters()), lr=cfg.lr * n / batch)
    gen = torch.Generator(device=dev).manual_seed(seed)
    best_count, best, stale = -1, starts[0], 0
    bar = tqdm(total=cfg.max_iters, desc="gradient", unit="step", disable=not progress, leave=False, file=sys.stderr)
    for it in range(1, cfg.max_iters + 1):
        idx = torch.randint(n, (batch,), generator=gen, device=dev)
        dist = _distances(centres, theta[idx], norm)  # (R, B, K)
        weights = torch.softmax(logits(idx).view(batch, r, k).transpose(0, 1), dim=2)
        loss = torch.relu((weights * dist).sum(dim=2) - eps).mean(dim=1)  # (R,): the official loss per task
        opt_c.zero_grad(set_to_none=True)
        opt_a.zero_grad(set_to_none=True)
        loss.sum().backward()
        opt_c.step()
        opt_a.step()
        bar.update()
        if it % cfg.eval_every and it != cfg.max_iters:
            continue
        now = centres.detach().to("cpu", torch.float64).numpy()
        inside = within(params, now.reshape(r * k, d), eps, norm, budget).reshape(n, r, k)
        counts = inside.any(axis=2).sum(axis=0)
        top = int(counts.argmax())
        stale = 0 if counts[top] > best_count else stale + 1
        if counts[top] > best_count:
            best_count, best = int(counts[top]), now[top].copy()
        bar.set_postfix(coverage=f"{best_count / n:.3f}")
        budget.check_time("gradient coverage")
        if best_count == n or stale >= cfg.patience:
            break
    bar.close()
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
