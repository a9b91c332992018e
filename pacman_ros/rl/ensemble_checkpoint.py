"""Between the batched training ensemble (torch) and member checkpoints (numpy tensors).

Kept apart from checkpoint.py so that loading a member for inference (every policy node) needs no
torch: the format and its validation are numpy and safetensors only; this file is what training,
resuming and test fixtures use.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import torch

from pacman_ros.policy.checkpoint import CheckpointMeta, save_member_files
from pacman_ros.rl.networks import EnsembleActor, EnsembleTwinCritic
from pacman_ros.rl.sac_config import SACConfig


def member_tensors(
    actor: EnsembleActor,
    k: int,
    critic: EnsembleTwinCritic | None = None,
    target: EnsembleTwinCritic | None = None,
    log_alpha: torch.Tensor | None = None,
) -> dict[str, np.ndarray]:
    """Member k's slice of the batched ensemble, in checkpoint names (critic parts optional)."""

    def arr(t: torch.Tensor) -> np.ndarray:
        return t.detach().to("cpu", torch.float32).numpy().copy()

    out: dict[str, np.ndarray] = {}
    *hidden, head = actor.net.layers
    for i, layer in enumerate(hidden):
        out[f"actor.hidden.{i}.weight"], out[f"actor.hidden.{i}.bias"] = arr(layer.weight[k]), arr(layer.bias[k, 0])
    a = actor.act_dim
    out["actor.mean.weight"], out["actor.mean.bias"] = arr(head.weight[k, :, :a]), arr(head.bias[k, 0, :a])
    out["actor.log_std.weight"], out["actor.log_std.bias"] = arr(head.weight[k, :, a:]), arr(head.bias[k, 0, a:])
    if critic is not None and target is not None and log_alpha is not None:
        for name, net in (("critic", critic), ("target", target)):
            for q in (0, 1):
                j = q * net.k + k
                for i, layer in enumerate(net.net.layers):
                    out[f"train.{name}.{q}.{i}.weight"] = arr(layer.weight[j])
                    out[f"train.{name}.{q}.{i}.bias"] = arr(layer.bias[j, 0])
                for i, norm in enumerate(net.net.norms):
                    out[f"train.{name}.{q}.{i}.norm.weight"] = arr(norm.weight[j, 0])
                    out[f"train.{name}.{q}.{i}.norm.bias"] = arr(norm.bias[j, 0])
        out["train.log_alpha"] = arr(log_alpha[k].reshape(1))
    return out


@torch.no_grad()
def load_member_into(
    tensors: Mapping[str, np.ndarray],
    k: int,
    actor: EnsembleActor,
    critic: EnsembleTwinCritic | None = None,
    target: EnsembleTwinCritic | None = None,
    log_alpha: torch.Tensor | None = None,
) -> None:
    """Inverse of member_tensors: copy a validated checkpoint into member k of the ensemble."""

    def put(dst: torch.Tensor, name: str) -> None:
        dst.copy_(torch.from_numpy(np.asarray(tensors[name])).reshape(dst.shape))

    *hidden, head = actor.net.layers
    for i, layer in enumerate(hidden):
        put(layer.weight[k], f"actor.hidden.{i}.weight")
        put(layer.bias[k, 0], f"actor.hidden.{i}.bias")
    a = actor.act_dim
    put(head.weight[k, :, :a], "actor.mean.weight")
    put(head.bias[k, 0, :a], "actor.mean.bias")
    put(head.weight[k, :, a:], "actor.log_std.weight")
    put(head.bias[k, 0, a:], "actor.log_std.bias")
    if critic is not None and target is not None and log_alpha is not None:
        for name, net in (("critic", critic), ("target", target)):
            for q in (0, 1):
                j = q * net.k + k
                for i, layer in enumerate(net.net.layers):
                    put(layer.weight[j], f"train.{name}.{q}.{i}.weight")
                    put(layer.bias[j, 0], f"train.{name}.{q}.{i}.bias")
                for i, norm in enumerate(net.net.norms):
                    put(norm.weight[j, 0], f"train.{name}.{q}.{i}.norm.weight")
                    put(norm.bias[j, 0], f"train.{name}.{q}.{i}.norm.bias")
        put(log_alpha[k], "train.log_alpha")


def init_policy_checkpoint(
    path: str | Path,
    *,
    family: str,
    obs_dim: int,
    act_dim: int,
    param_dim: int,
    seed: int = 0,
    hidden: Sequence[int] = (256, 256),
    action_low: Sequence[float] | float = -1.0,
    action_high: Sequence[float] | float = 1.0,
    training_state: bool = False,
) -> Path:
    """Write an untrained (random-init) member: a valid checkpoint for graph tests, no training needed;
    ``training_state`` adds random-init critics and the default temperature beside it, to fine-tune from."""
    low = np.broadcast_to(np.asarray(action_low, dtype=np.float64), (act_dim,))
    high = np.broadcast_to(np.asarray(action_high, dtype=np.float64), (act_dim,))
    meta = CheckpointMeta(
        family=family,
        obs_dim=obs_dim,
        act_dim=act_dim,
        param_dim=param_dim,
        hidden=tuple(int(h) for h in hidden),
        steps=0,
        obs_mean=(0.0,) * obs_dim,
        obs_std=(1.0,) * obs_dim,
        param_mean=(0.0,) * param_dim,
        param_std=(1.0,) * param_dim,
        action_low=tuple(low.tolist()),
        action_high=tuple(high.tolist()),
    )
    meta.check(str(path))
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        actor = EnsembleActor(1, obs_dim + param_dim, act_dim, meta.hidden, torch.tensor(low), torch.tensor(high))
        critic = EnsembleTwinCritic(1, obs_dim + param_dim + act_dim, meta.hidden) if training_state else None
    alpha = torch.full((1,), float(np.log(SACConfig().alpha)))  # the temperature a fresh learner starts from
    return save_member_files(path, meta, member_tensors(actor, 0, critic, critic, alpha))
