"""The batched ensemble must behave exactly like K separate networks and K separate buffers."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pacman_ros.rl.networks import EnsembleActor, EnsembleMLP, EnsembleTwinCritic
from pacman_ros.rl.replay import EnsembleReplay


def test_members_do_not_mix() -> None:
    """Member 0's output and gradients are those of a 1-member MLP with its weights, whatever member 1 sees."""
    torch.manual_seed(0)
    big, small = EnsembleMLP(3, (5, 16, 16, 2)), EnsembleMLP(1, (5, 16, 16, 2))
    with torch.no_grad():
        for b, s in zip(big.layers, small.layers):
            s.weight.copy_(b.weight[1:2])
            s.bias.copy_(b.bias[1:2])
    x = torch.randn(3, 8, 5)
    big(x).pow(2).sum().backward()
    small(x[1:2]).pow(2).sum().backward()
    for b, s in zip(big.layers, small.layers):
        torch.testing.assert_close(b.weight.grad[1:2], s.weight.grad)
        torch.testing.assert_close(b.bias.grad[1:2], s.bias.grad)


def test_frozen_weights_get_no_gradient_but_inputs_do() -> None:
    critic = EnsembleTwinCritic(2, 4, (8,))
    x = torch.randn(2, 3, 4, requires_grad=True)
    critic(x, critic.net.weights(frozen=True)).sum().backward()
    assert x.grad is not None and all(p.grad is None for p in critic.parameters())


def test_bfloat16_hidden_layers_track_float32() -> None:
    torch.manual_seed(0)
    mlp = EnsembleMLP(2, (6, 64, 64, 1))
    x = torch.randn(2, 32, 6)
    want = mlp(x)
    mlp.compute_dtype = torch.bfloat16
    got = mlp(x)
    assert got.dtype == torch.float32  # the output layer stays float32
    torch.testing.assert_close(got, want, atol=0.05, rtol=0.05)


def test_actor_actions_in_bounds_and_log_prob_finite() -> None:
    actor = EnsembleActor(2, 3, 2, (16, 16), torch.tensor([-2.0, 0.0]), torch.tensor([2.0, 1.0]))
    a, logp = actor.sample(torch.randn(2, 100, 3) * 10)
    assert a.shape == (2, 100, 2) and logp.shape == (2, 100) and torch.isfinite(logp).all()
    assert (a[..., 0].abs() <= 2).all() and (a[..., 1] >= 0).all() and (a[..., 1] <= 1).all()


def test_replay_keeps_members_apart_and_wraps() -> None:
    replay = EnsembleReplay(k=2, capacity=5, obs_dim=3, act_dim=1)
    for t in range(7):  # wraps after 5
        obs = np.array([[t, t, t], [100 + t] * 3], dtype=float)
        replay.add(obs, obs + 1, np.array([[t], [-t]]), np.array([t, -t]), np.array([0, 1]), np.array([0, 1]))
    assert replay.size == 5 and replay.pos == 2
    b = replay.sample(64, torch.Generator().manual_seed(0))
    assert b.obs.shape == (2, 64, 3) and b.actions.shape == (2, 64, 1) and b.tasks.dtype == torch.int64
    assert set(b.obs[0, :, 0].tolist()) <= {2.0, 3.0, 4.0, 5.0, 6.0}  # the two oldest were overwritten
    assert (b.obs[1, :, 0] >= 100).all() and (b.terminated[1] == 1).all() and (b.tasks[1] == 1).all()
    torch.testing.assert_close(b.next_obs, b.obs + 1)
    torch.testing.assert_close(b.rewards[0], b.obs[0, :, 0])


def test_replay_refuses_bad_sizes_and_empty_sampling() -> None:
    with pytest.raises(ValueError, match="capacity"):
        EnsembleReplay(k=1, capacity=0, obs_dim=1, act_dim=1)
    with pytest.raises(RuntimeError, match="empty"):
        EnsembleReplay(k=1, capacity=3, obs_dim=1, act_dim=1).sample(4)
