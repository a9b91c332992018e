"""A compact CleanRL-style SAC (sac_continuous_action.py): the speed reference for bench_sac.py.

Written for this benchmark, not used by the package: plain nn.Linear 256x256 MLPs, a numpy replay
buffer, batch 256, one critic step per env step, the actor and temperature updated twice every
second step (CleanRL's policy_frequency=2 loop), Adam with torch's defaults, one environment.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

LOG_STD_MIN, LOG_STD_MAX = -5, 2


class SoftQNetwork(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int) -> None:
        super().__init__()
        self.fc1 = nn.Linear(obs_dim + act_dim, 256)
        self.fc2 = nn.Linear(256, 256)
        self.fc3 = nn.Linear(256, 1)

    def forward(self, x: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        x = F.relu(self.fc1(torch.cat([x, a], 1)))
        x = F.relu(self.fc2(x))
        return self.fc3(x)


class Actor(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int, low: np.ndarray, high: np.ndarray) -> None:
        super().__init__()
        self.fc1 = nn.Linear(obs_dim, 256)
        self.fc2 = nn.Linear(256, 256)
        self.fc_mean = nn.Linear(256, act_dim)
        self.fc_logstd = nn.Linear(256, act_dim)
        self.register_buffer("action_scale", torch.tensor((high - low) / 2.0, dtype=torch.float32))
        self.register_buffer("action_bias", torch.tensor((high + low) / 2.0, dtype=torch.float32))

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x = F.relu(self.fc1(x))
        x = F.relu(self.fc2(x))
        mean = self.fc_mean(x)
        log_std = torch.tanh(self.fc_logstd(x))
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (log_std + 1)
        return mean, log_std

    def get_action(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        mean, log_std = self(x)
        std = log_std.exp()
        normal = torch.distributions.Normal(mean, std)
        x_t = normal.rsample()
        y_t = torch.tanh(x_t)
        action = y_t * self.action_scale + self.action_bias
        log_prob = normal.log_prob(x_t)
        log_prob -= torch.log(self.action_scale * (1 - y_t.pow(2)) + 1e-6)
        log_prob = log_prob.sum(1, keepdim=True)
        mean = torch.tanh(mean) * self.action_scale + self.action_bias
        return action, log_prob, mean


class ReplayBuffer:
    def __init__(self, size: int, obs_dim: int, act_dim: int) -> None:
        self.obs = np.zeros((size, obs_dim), np.float32)
        self.next_obs = np.zeros((size, obs_dim), np.float32)
        self.actions = np.zeros((size, act_dim), np.float32)
        self.rewards = np.zeros((size, 1), np.float32)
        self.dones = np.zeros((size, 1), np.float32)
        self.pos, self.full, self.size_ = 0, False, size

    def add(self, obs, next_obs, action, reward, done) -> None:
        self.obs[self.pos], self.next_obs[self.pos], self.actions[self.pos] = obs, next_obs, action
        self.rewards[self.pos], self.dones[self.pos] = reward, done
        self.pos = (self.pos + 1) % self.size_
        self.full = self.full or self.pos == 0

    def sample(self, n: int, rng: np.random.Generator):
        idx = rng.integers(0, self.size_ if self.full else self.pos, n)
        return tuple(
            torch.from_numpy(a[idx]) for a in (self.obs, self.actions, self.next_obs, self.rewards, self.dones)
        )


class CleanRLSAC:
    """CleanRL's update loop, step for step; `run(steps)` trains one env for that many env steps."""

    def __init__(
        self, env_id: str = "HalfCheetah-v5", seed: int = 0, learning_starts: int = 5000, buffer_size: int = 1_000_000
    ) -> None:
        torch.manual_seed(seed)
        self.env = gym.make(env_id)
        self.env.action_space.seed(seed)
        obs_dim = self.env.observation_space.shape[0]
        act_dim = self.env.action_space.shape[0]
        low, high = self.env.action_space.low, self.env.action_space.high
        self.actor = Actor(obs_dim, act_dim, low, high)
        self.qf1, self.qf2 = SoftQNetwork(obs_dim, act_dim), SoftQNetwork(obs_dim, act_dim)
        self.qf1_target, self.qf2_target = SoftQNetwork(obs_dim, act_dim), SoftQNetwork(obs_dim, act_dim)
        self.qf1_target.load_state_dict(self.qf1.state_dict())
        self.qf2_target.load_state_dict(self.qf2.state_dict())
        self.q_optimizer = torch.optim.Adam(list(self.qf1.parameters()) + list(self.qf2.parameters()), lr=1e-3)
        self.actor_optimizer = torch.optim.Adam(list(self.actor.parameters()), lr=3e-4)
        self.target_entropy = -float(act_dim)
        self.log_alpha = torch.zeros(1, requires_grad=True)
        self.alpha = self.log_alpha.exp().item()
        self.a_optimizer = torch.optim.Adam([self.log_alpha], lr=1e-3)
        self.rb = ReplayBuffer(buffer_size, obs_dim, act_dim)
        self.rng = np.random.default_rng(seed)
        self.learning_starts = learning_starts
        self.global_step = 0
        self.obs, _ = self.env.reset(seed=seed)
        self.episode_return, self.returns = 0.0, []

    def run(self, steps: int) -> None:
        for _ in range(steps):
            if self.global_step < self.learning_starts:
                action = self.env.action_space.sample()
            else:
                action, _, _ = self.actor.get_action(torch.Tensor(self.obs).unsqueeze(0))
                action = action.detach().numpy()[0]
            next_obs, reward, term, trunc, _ = self.env.step(action)
            self.rb.add(self.obs, next_obs, action, reward, term)
            self.episode_return += float(reward)
            self.obs = next_obs
            if term or trunc:
                self.returns.append(self.episode_return)
                self.episode_return = 0.0
                self.obs, _ = self.env.reset()
            if self.global_step > self.learning_starts:
                self.update()
            self.global_step += 1

    def update(self, gamma: float = 0.99, tau: float = 0.005, batch_size: int = 256) -> None:
        obs, actions, next_obs, rewards, dones = self.rb.sample(batch_size, self.rng)
        with torch.no_grad():
            next_actions, next_log_pi, _ = self.actor.get_action(next_obs)
            qf1_next = self.qf1_target(next_obs, next_actions)
            qf2_next = self.qf2_target(next_obs, next_actions)
            min_next = torch.min(qf1_next, qf2_next) - self.alpha * next_log_pi
            next_q = rewards.flatten() + (1 - dones.flatten()) * gamma * min_next.view(-1)
        qf1_a = self.qf1(obs, actions).view(-1)
        qf2_a = self.qf2(obs, actions).view(-1)
        qf_loss = F.mse_loss(qf1_a, next_q) + F.mse_loss(qf2_a, next_q)
        self.q_optimizer.zero_grad()
        qf_loss.backward()
        self.q_optimizer.step()
        if self.global_step % 2 == 0:  # policy_frequency = 2: two actor steps every second env step
            for _ in range(2):
                pi, log_pi, _ = self.actor.get_action(obs)
                min_qf_pi = torch.min(self.qf1(obs, pi), self.qf2(obs, pi))
                actor_loss = ((self.alpha * log_pi) - min_qf_pi).mean()
                self.actor_optimizer.zero_grad()
                actor_loss.backward()
                self.actor_optimizer.step()
                with torch.no_grad():
                    _, log_pi, _ = self.actor.get_action(obs)
                alpha_loss = (-self.log_alpha.exp() * (log_pi + self.target_entropy)).mean()
                self.a_optimizer.zero_grad()
                alpha_loss.backward()
                self.a_optimizer.step()
                self.alpha = self.log_alpha.exp().item()
        for param, target_param in zip(self.qf1.parameters(), self.qf1_target.parameters()):
            target_param.data.copy_(tau * param.data + (1 - tau) * target_param.data)
        for param, target_param in zip(self.qf2.parameters(), self.qf2_target.parameters()):
            target_param.data.copy_(tau * param.data + (1 - tau) * target_param.data)
