"""Batched ensemble networks: K independent MLPs evaluated with one batched matmul per layer.

A committee's K members share one architecture, so their weights are stacked as (K, in, out)
and every layer is a single torch.baddbmm over all members. That turns K small matrix products
into one larger one, which is where the training throughput comes from. Members never mix:
member k only ever multiplies its own slice of every weight.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import cast

import torch
from torch import nn

LOG_STD_MIN = -5.0  # the policy's log standard deviation is squashed into [MIN, MAX] (CleanRL)
LOG_STD_MAX = 2.0


class EnsembleLinear(nn.Module):
    """K affine maps y_k = x_k @ W_k + b_k, with W shaped (K, in, out); parameters are float32."""

    def __init__(self, k: int, in_features: int, out_features: int) -> None:
        super().__init__()
        self.weight = nn.Parameter(torch.empty(k, in_features, out_features))
        self.bias = nn.Parameter(torch.empty(k, 1, out_features))
        bound = 1.0 / math.sqrt(in_features)  # nn.Linear's default initialisation, per member
        nn.init.uniform_(self.weight, -bound, bound)
        nn.init.uniform_(self.bias, -bound, bound)


class EnsembleLayerNorm(nn.Module):
    """Per-member gain and shift of a layer normalisation, (K, 1, width) each: starts as the identity."""

    def __init__(self, k: int, width: int) -> None:
        super().__init__()
        self.weight = nn.Parameter(torch.ones(k, 1, width))
        self.bias = nn.Parameter(torch.zeros(k, 1, width))


# Per layer (W, b), or (W, b, gain, shift) for a hidden layer that is layer-normalised.
Weights = list[tuple[torch.Tensor, ...]]


class EnsembleMLP(nn.Module):
    """ReLU MLP of EnsembleLinear layers, `sizes` = (in, hidden..., out), linear output layer.

    layer_norm: every hidden layer is layer-normalised (with a learned gain and shift) before its ReLU,
    as in RLPD's critics (Ball et al., 2023): it bounds the features, and so the Q-values a critic can
    extrapolate to on actions its data never held. Each row is normalised on its own: members never mix.

    A 1-wide output layer (a critic's) is a product and a sum over the features rather than a baddbmm: the same
    arithmetic, and its backward is elementwise where bmm's is a slow (B, 1) x (1, width) outer product.

    Every layer but the output one can compute in a lower precision (bfloat16: AMX on recent Xeons,
    several times the float32 matmul rate); the output layer stays float32, so Q-values and action
    means keep full precision, and the parameters and their gradients are float32 throughout.
    """

    def __init__(self, k: int, sizes: Sequence[int], layer_norm: bool = False) -> None:
        super().__init__()
        # A ModuleList registers the layers; typed as what it holds.
        self.layers = cast(
            Sequence[EnsembleLinear], nn.ModuleList(EnsembleLinear(k, a, b) for a, b in zip(sizes[:-1], sizes[1:]))
        )
        self.norms = cast(
            Sequence[EnsembleLayerNorm],
            nn.ModuleList(EnsembleLayerNorm(k, width) for width in sizes[1:-1]) if layer_norm else nn.ModuleList(),
        )
        self.compute_dtype = torch.float32

    def weights(self, frozen: bool = False, compute_dtype: torch.dtype | None = None) -> Weights:
        """Per layer (W, b) in the dtype it computes in (default: self.compute_dtype).

        frozen: detached, so no gradient reaches the parameters (a critic seen by the actor loss).
        """
        dtype = self.compute_dtype if compute_dtype is None else compute_dtype
        out: Weights = []
        last = len(self.layers) - 1
        for i, layer in enumerate(self.layers):
            params: list[torch.Tensor] = [layer.weight, layer.bias]
            if i < len(self.norms):
                params += [self.norms[i].weight, self.norms[i].bias]
            if frozen:
                params = [p.detach() for p in params]
            if i < last and dtype != torch.float32:
                params = [p.to(dtype) for p in params]
            out.append(tuple(params))
        return out

    def forward(self, x: torch.Tensor, weights: Weights | None = None) -> torch.Tensor:
        """x: (K, B, in) -> (K, B, out) float32."""
        weights = self.weights() if weights is None else weights
        last = len(weights) - 1
        for i, (w, b, *norm) in enumerate(weights):
            if w.shape[-1] == 1:  # a Q-value; a bf16 x is promoted to w's float32 in the product
                x = (x * w.transpose(1, 2)).sum(-1, keepdim=True) + b
            else:
                x = torch.baddbmm(b, x.to(w.dtype), w)
            if norm:
                gain, shift = norm
                x = torch.addcmul(shift, torch.layer_norm(x, (x.shape[-1],)), gain)
            if i < last:
                x = torch.relu_(x)
        return x


class EnsembleActor(nn.Module):
    """Tanh-squashed Gaussian policy per member; input is the normalised [obs, task params].

    The output layer holds the mean and the log-std heads side by side (2 * act_dim outputs).
    """

    action_scale: torch.Tensor  # buffers, (K, 1, act)
    action_bias: torch.Tensor

    def __init__(
        self,
        k: int,
        in_dim: int,
        act_dim: int,
        hidden: Sequence[int],
        action_low: torch.Tensor,
        action_high: torch.Tensor,
    ) -> None:
        super().__init__()
        self.act_dim = act_dim
        self.net = EnsembleMLP(k, (in_dim, *hidden, 2 * act_dim))
        low = torch.as_tensor(action_low, dtype=torch.float32).reshape(-1, 1, act_dim).expand(k, 1, act_dim)
        high = torch.as_tensor(action_high, dtype=torch.float32).reshape(-1, 1, act_dim).expand(k, 1, act_dim)
        self.register_buffer("action_scale", ((high - low) / 2).clone())
        self.register_buffer("action_bias", ((high + low) / 2).clone())

    def forward(self, x: torch.Tensor, weights: Weights | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(K, B, in) -> mean, log_std, each (K, B, act)."""
        mean, log_std = self.net(x, weights).split(self.act_dim, dim=-1)
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (torch.tanh(log_std) + 1)
        return mean, log_std

    def sample(self, x: torch.Tensor, weights: Weights | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Reparameterised action (K, B, act) and its log-probability (K, B) under the squashed Gaussian."""
        mean, log_std = self(x, weights)
        std = log_std.exp()
        noise = torch.randn_like(mean)
        u = mean + std * noise
        y = torch.tanh(u)
        # log N(u; mean, std) - log|d(scale * tanh(u))/du|, summed over action dimensions
        log_prob = (
            -0.5 * noise.pow(2)
            - log_std
            - 0.5 * math.log(2 * math.pi)
            - torch.log(self.action_scale * (1 - y.pow(2)) + 1e-6)
        ).sum(-1)
        return y * self.action_scale + self.action_bias, log_prob

    def deterministic(self, x: torch.Tensor, weights: Weights | None = None) -> torch.Tensor:
        """tanh of the mean, scaled to the action bounds: what a deployed member does."""
        mean, _ = self(x, weights)
        return torch.tanh(mean) * self.action_scale + self.action_bias


class EnsembleTwinCritic(nn.Module):
    """Both Q-networks of all K members as one ensemble of 2K MLPs (index q * K + k)."""

    def __init__(self, k: int, in_dim: int, hidden: Sequence[int], layer_norm: bool = False) -> None:
        super().__init__()
        self.k = k
        self.net = EnsembleMLP(2 * k, (in_dim, *hidden, 1), layer_norm)

    def forward(self, x: torch.Tensor, weights: Weights | None = None) -> torch.Tensor:
        """x: (K, B, obs+params+act) -> Q values (2, K, B)."""
        q = self.net(torch.cat((x, x), dim=0), weights)
        return q.view(2, self.k, x.shape[1])
