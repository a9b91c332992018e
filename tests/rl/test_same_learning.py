"""Same learning: a change to the update (bfloat16 hidden layers, here) must move what the learner learns less than
noise does (issue 42).

The noise is what drawing other batches does to the same learner: from the same start and the same replay buffer
(real HalfCheetahVel transitions), 300 updates with a different sampling seed change the networks' parameter
deltas by about 23 % of their size. bfloat16 hidden layers, on the same batches, change them by about 2 %. The
test requires the change below half the noise, so a speed-up that changes what is learned (a dropped term, a
wrong cast, a stale weight) fails it, and bf16's rounding does not. The seed-level comparison of whole runs is
experiments/halfcheetah_vel_dtype_*.yaml (docs/experiments.md).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pacman_ros.rl.sac import EnsembleSAC
from pacman_ros.rl.sac_config import SACConfig
from pacman_ros.sim.env import make_env
from pacman_ros.tasks.registry import get_family

TRANSITIONS, UPDATES = 1000, 300


def learner(matmul_dtype: str) -> EnsembleSAC:
    """One member (64x64, batch 64, seed 0) with TRANSITIONS random-action HalfCheetahVel steps in its buffer."""
    config = SACConfig(hidden=(64, 64), batch_size=64, learning_starts=100, matmul_dtype=matmul_dtype, threads=1)
    family = get_family("halfcheetah_vel")
    tasks = family.tasks("train")
    env = make_env(family, tasks[0], seed=0)
    low, high = env.action_space.low, env.action_space.high
    agent = EnsembleSAC(
        1, env.observation_space.shape[0], len(low), np.array([t.params for t in tasks]), low, high, config
    )
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    for _ in range(TRANSITIONS):
        action = rng.uniform(low, high)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        agent.observe(obs[None], next_obs[None], action[None], np.array([reward]), np.array([terminated]), np.zeros(1))
        obs = env.reset()[0] if terminated or truncated else next_obs
    env.close()
    return agent


def learned(matmul_dtype: str, batch_seed: int) -> torch.Tensor:
    """What UPDATES updates change in the actor's and critics' parameters, as one vector."""
    agent = learner(matmul_dtype)
    agent.generator.manual_seed(batch_seed)
    params = [*agent.actor.parameters(), *agent.critic.parameters()]
    before = torch.cat([p.detach().flatten().clone() for p in params])
    for _ in range(UPDATES):
        agent.update()
    return torch.cat([p.detach().flatten() for p in params]) - before


@pytest.fixture(scope="module")
def reference() -> torch.Tensor:
    return learned("float32", batch_seed=0)


def relative(change: torch.Tensor, reference: torch.Tensor) -> float:
    return float((change - reference).norm() / reference.norm())


def test_bfloat16_hidden_layers_learn_what_float32_learns_within_noise(reference: torch.Tensor) -> None:
    noise = relative(learned("float32", batch_seed=1), reference)
    change = relative(learned("bfloat16", batch_seed=0), reference)
    assert noise > 0.05, f"other batches moved the learning by {noise:.3f} only: the noise is no yardstick"
    assert change < noise / 2, f"bfloat16 moved the learning by {change:.3f}, the batches' noise is {noise:.3f}"
