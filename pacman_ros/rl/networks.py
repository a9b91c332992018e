"""Batched ensemble networks: K independent MLPs evaluated with one batched matmul per layer.

A committee's K members share one architecture, so their weights are stacked as (K, in, out)
and every layer is a single torch.baddbmm over all members. That turns K small matrix products
into one larger one, which is where the training throughput comes from. Members never mix:
member k only ever multiplies its own slice of every weight.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn

LOG_STD_MIN = -5.0  # the policy's log standard deviation is squashed into [MIN, MAX] (CleanRL)
LOG_STD_MAX = 2.0


class EnsembleLinear(nn.Module):
    """K affine maps y_k = x_k @ W_k + b_k, with W shaped (K, in, out)."""

    def __init__(self, k: int, in_features: int, out_features: int) -> None:
        super().__init__()
        self.weight = nn.Parameter(torch.empty(k, in_features, out_features))
        self.bias = nn.Parameter(torch.empty(k, 1, out_features))
        bound = 1.0 / math.sqrt(in_features)  # nn.Linear's default initialisation, per member
        nn.init.uniform_(self.weight, -bound, bound)
        nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, x: torch.Tensor, frozen: bool = False) -> torch.Tensor:
        """x: (K, B, in) -> (K, B, out). frozen: no gradient reaches the weights (cheaper backward)."""
        if frozen:
            return torch.baddbmm(self.bias.detach(), x, self.weight.detach())
        return torch.baddbmm(self.bias, x, self.weight)


class EnsembleMLP(nn.Module):
    """ReLU MLP of EnsembleLinear layers; `sizes` = (in, hidden..., out), no activation at the end."""

    def __init__(self, k: int, sizes: Sequence[int]) -> None:
        super().__init__()
        self.layers = nn.ModuleList(EnsembleLinear(k, a, b) for a, b in zip(sizes[:-1], sizes[1:]))

    def forward(self, x: torch.Tensor, frozen: bool = False) -> torch.Tensor:
        for i, layer in enumerate(self.layers):
            x = layer(x, frozen)
            if i < len(self.layers) - 1:
                x = torch.relu(x)
        return x


class EnsembleActor(nn.Module):
    """Tanh-squashed Gaussian policy per member; input is the normalised [obs, task params]."""

    def __init__(self, k: int, in_dim: int, act_dim: int, hidden: Sequence[int],
                 action_low: torch.Tensor, action_high: torch.Tensor) -> None:
        super().__init__()
        self.act_dim = act_dim
        self.trunk = EnsembleMLP(k, (in_dim, *hidden))
        # mean and log_std heads fused into one layer: one baddbmm instead of two
        self.head = EnsembleLinear(k, hidden[-1], 2 * act_dim)
        low = torch.as_tensor(action_low, dtype=torch.float32).reshape(-1, 1, act_dim).expand(k, 1, act_dim)
        high = torch.as_tensor(action_high, dtype=torch.float32).reshape(-1, 1, act_dim).expand(k, 1, act_dim)
        self.register_buffer("action_scale", ((high - low) / 2).clone())
        self.register_buffer("action_bias", ((high + low) / 2).clone())

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(K, B, in) -> mean, log_std, each (K, B, act)."""
        h = torch.relu(self.trunk(x))
        mean, log_std = self.head(h).split(self.act_dim, dim=-1)
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (torch.tanh(log_std) + 1)
        return mean, log_std

    def sample(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Reparameterised action (K, B, act) and its log-probability (K, B) under the squashed Gaussian."""
        mean, log_std = self(x)
        std = log_std.exp()
        u = mean + std * torch.randn_like(mean)
        y = torch.tanh(u)
        # log N(u; mean, std) - log|d tanh(u)/du| - log scale, summed over action dimensions
        log_prob = (-0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)
                    - torch.log(self.action_scale * (1 - y.pow(2)) + 1e-6)).sum(-1)
        return y * self.action_scale + self.action_bias, log_prob

    def deterministic(self, x: torch.Tensor) -> torch.Tensor:
        """tanh of the mean, scaled to the action bounds: what a deployed member does."""
        mean, _ = self(x)
        return torch.tanh(mean) * self.action_scale + self.action_bias


class EnsembleTwinCritic(nn.Module):
    """Both Q-networks of all K members as one ensemble of 2K MLPs (index q * K + k)."""

    def __init__(self, k: int, in_dim: int, hidden: Sequence[int]) -> None:
        super().__init__()
        self.k = k
        self.net = EnsembleMLP(2 * k, (in_dim, *hidden, 1))

    def forward(self, x: torch.Tensor, frozen: bool = False) -> torch.Tensor:
        """x: (K, B, obs+params+act) -> Q values (2, K, B)."""
        q = self.net(torch.cat((x, x), dim=0), frozen)
        return q.view(2, self.k, x.shape[1])
