"""The learner learns: Pendulum-v1 to better than -400 mean return on a budget that runs in minutes.

Two members train side by side in one ensemble (two seeds for the price of one run), then each is
saved, loaded as a deployed Policy and evaluated deterministically: the score is what a policy node
would get, not a training-time estimate.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from pacman_ros.policy.inference import load_policy
from pacman_ros.rl.rollout import LockstepRunner
from pacman_ros.rl.sac import EnsembleSAC, SACConfig

STEPS = 6000  # per member; CleanRL-style SAC typically solves Pendulum (about -150) by 5-10k steps
HIDDEN = (64, 64)  # Pendulum needs no more: both members reach about -143 here, at a fraction of 256x256's cost


def test_pendulum_learns(tmp_path: Path) -> None:
    k = 2
    envs = [gym.make("Pendulum-v1") for _ in range(k)]
    space = envs[0].action_space
    cfg = SACConfig(hidden=HIDDEN, learning_starts=1000, threads=1, seed=1)
    learner = EnsembleSAC(k, 3, 1, np.zeros((1, 0)), space.low, space.high, cfg, capacity=STEPS)
    history = LockstepRunner(learner, envs, [[0]] * k, lambda env, i: None, seed=0).run(STEPS)
    assert len(history) == k * STEPS // 200

    scores = []
    for member in range(k):
        policy = load_policy(learner.save_member(member, tmp_path / f"m{member}.safetensors", "pendulum"))
        env = envs[member]
        returns = []
        for episode in range(5):
            obs, _ = env.reset(seed=100 + episode)
            total, done = 0.0, False
            while not done:
                obs, reward, terminated, truncated, _ = env.step(policy.act(obs, np.zeros(0)))
                total += float(reward)
                done = terminated or truncated
            returns.append(total)
        scores.append(float(np.mean(returns)))
    print(f"deterministic mean return per member: {scores}")
    assert np.mean(scores) > -400, f"members scored {scores}"
