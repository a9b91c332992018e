"""One replay buffer per committee member, all K held in one preallocated tensor.

Every member steps its own environment once per training step, so the K buffers fill in lock
step and share one write position. Each transition is one row of a (K, capacity, width) tensor:
[obs, next_obs, action, reward, terminated, task index]. Sampling is a single index_select over
all members (a batch of B rows per member), then views: no per-field gathers, no Python loops.
Task parameters are not stored per row (they can be 3072-d embeddings); rows hold an index into
the learner's table of task parameters.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch


class Batch(NamedTuple):
    """Views into one sampled block; every field has leading dims (K, B)."""

    obs: torch.Tensor  # (K, B, obs_dim) raw observations
    next_obs: torch.Tensor  # (K, B, obs_dim)
    actions: torch.Tensor  # (K, B, act_dim)
    rewards: torch.Tensor  # (K, B)
    terminated: torch.Tensor  # (K, B) 1.0 where the episode ended in a terminal state (not a time limit)
    tasks: torch.Tensor  # (K, B) int64 index into the task-parameter table


class EnsembleReplay:
    """K ring buffers of equal capacity, written together, sampled together."""

    def __init__(self, k: int, capacity: int, obs_dim: int, act_dim: int, device: torch.device | str = "cpu") -> None:
        if k < 1 or capacity < 1:
            raise ValueError(f"replay needs k >= 1 and capacity >= 1; got k={k}, capacity={capacity}")
        self.k, self.capacity, self.obs_dim, self.act_dim = k, capacity, obs_dim, act_dim
        self.width = 2 * obs_dim + act_dim + 3
        self.device = torch.device(device)
        self.data = torch.zeros(k, capacity, self.width, dtype=torch.float32, device=self.device)
        self._flat = self.data.view(k * capacity, self.width)
        self._offsets = (torch.arange(k, device=self.device) * capacity).view(k, 1)
        self._row = np.zeros((k, self.width), dtype=np.float32)  # staging row: one host->tensor copy per add
        self.pos = 0
        self.size = 0

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        actions: np.ndarray,
        rewards: np.ndarray,
        terminated: np.ndarray,
        tasks: np.ndarray,
    ) -> None:
        """One transition per member: arrays with leading dimension K."""
        o, a, row = self.obs_dim, self.act_dim, self._row
        row[:, :o] = obs
        row[:, o : 2 * o] = next_obs
        row[:, 2 * o : 2 * o + a] = actions
        row[:, -3] = rewards
        row[:, -2] = terminated
        row[:, -1] = tasks  # exact in float32 below 2**24 tasks
        self.data[:, self.pos].copy_(torch.from_numpy(row))
        self.pos = (self.pos + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, generator: torch.Generator | None = None) -> Batch:
        """batch_size rows per member, uniformly with replacement from that member's own buffer."""
        if self.size == 0:
            raise RuntimeError("cannot sample from an empty replay buffer")
        idx = torch.randint(self.size, (self.k, batch_size), device=self.device, generator=generator)
        rows = self._flat.index_select(0, (idx + self._offsets).view(-1)).view(self.k, batch_size, self.width)
        o, a = self.obs_dim, self.act_dim
        return Batch(
            rows[..., :o],
            rows[..., o : 2 * o],
            rows[..., 2 * o : 2 * o + a],
            rows[..., -3],
            rows[..., -2],
            rows[..., -1].long(),
        )

    def observations(self) -> torch.Tensor:
        """Every stored observation, (K, size, obs_dim): what the normalisation statistics come from."""
        return self.data[:, : self.size, : self.obs_dim]
