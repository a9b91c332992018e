"""The training loop: K environments, one per member, stepped in lock step with one EnsembleSAC.

Each member cycles through its cluster's tasks, one task per episode, in turn (the order is
fixed, so every task of a cluster gets the same share of episodes). Time-limit truncation is not a
terminal state: the stored transition keeps bootstrapping, as in CleanRL.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pacman_ros.rl.sac import EnsembleSAC

if TYPE_CHECKING:
    from pacman_ros.sim.env import TaskEnv


@dataclass(frozen=True)
class EpisodeRecord:
    """One finished training episode of one member."""

    member: int
    task: int  # index into the learner's task table
    ret: float  # undiscounted return
    length: int
    member_step: int  # the member's env steps when the episode ended
    success: bool  # info["success"] at any step (False for families without success)


class LockstepRunner:
    """Drives K envs for a K-member learner: act, step, store, update; one env step per member per call."""

    def __init__(
        self,
        learner: EnsembleSAC,
        envs: Sequence[TaskEnv],
        member_tasks: Sequence[Sequence[int]],
        assign_task: Callable[[TaskEnv, int], object],
        seed: int = 0,
    ) -> None:
        """member_tasks[k]: task-table indices member k trains on; assign_task(env, index) switches an env's task."""
        if len(envs) != learner.k or len(member_tasks) != learner.k:
            raise ValueError(
                f"need one env and one task list per member: k={learner.k}, "
                f"{len(envs)} envs, {len(member_tasks)} task lists"
            )
        if any(len(t) == 0 for t in member_tasks):
            raise ValueError("every member needs at least one task to train on")
        self.learner, self.envs, self.assign_task = learner, list(envs), assign_task
        self.member_tasks = [list(t) for t in member_tasks]
        self._turn = [0] * learner.k  # which of its tasks each member runs next
        self.tasks = np.zeros(learner.k, dtype=np.int64)
        self.obs = np.zeros((learner.k, learner.obs_dim))
        self._ret = np.zeros(learner.k)
        self._len = np.zeros(learner.k, dtype=np.int64)
        self._success = np.zeros(learner.k, dtype=bool)
        for k in range(learner.k):
            self._start_episode(k, seed=seed + k)

    def state(self) -> dict[str, list]:
        """The running episodes as JSON-able lists (the observations, an array, go beside: resume.py)."""
        return {
            "turn": list(self._turn),
            "tasks": self.tasks.tolist(),
            "ret": self._ret.tolist(),
            "len": self._len.tolist(),
            "success": self._success.tolist(),
        }

    def restore(self, state: dict[str, list], obs: np.ndarray) -> None:
        """Inverse of state(); each env is switched back to its episode's task (its physics come after)."""
        self._turn = [int(t) for t in state["turn"]]
        self.tasks = np.asarray(state["tasks"], dtype=np.int64)
        self._ret = np.asarray(state["ret"], dtype=np.float64)
        self._len = np.asarray(state["len"], dtype=np.int64)
        self._success = np.asarray(state["success"], dtype=bool)
        self.obs = np.asarray(obs, dtype=np.float64).reshape(self.obs.shape).copy()
        for env, task in zip(self.envs, self.tasks):
            self.assign_task(env, int(task))

    def _start_episode(self, k: int, seed: int | None = None) -> None:
        tasks = self.member_tasks[k]
        self.tasks[k] = tasks[self._turn[k] % len(tasks)]
        self._turn[k] += 1
        self.assign_task(self.envs[k], int(self.tasks[k]))
        self.obs[k], _ = self.envs[k].reset(seed=seed)
        self._ret[k], self._len[k], self._success[k] = 0.0, 0, False

    def step(self) -> list[EpisodeRecord]:
        """One env step and (once warmed up) one gradient step for every member; returns finished episodes."""
        learner = self.learner
        actions = learner.explore(self.obs, self.tasks)
        next_obs = np.empty_like(self.obs)
        rewards = np.empty(learner.k)
        terminated = np.zeros(learner.k)
        done: list[int] = []
        for k, env in enumerate(self.envs):
            next_obs[k], rewards[k], term, trunc, info = env.step(actions[k])
            terminated[k] = float(term)
            self._success[k] |= bool(info.get("success", False))
            if term or trunc:
                done.append(k)
        learner.observe(self.obs, next_obs, actions, rewards, terminated, self.tasks)
        self._ret += rewards
        self._len += 1
        self.obs = next_obs
        records = []
        for k in done:
            records.append(
                EpisodeRecord(
                    k,
                    int(self.tasks[k]),
                    float(self._ret[k]),
                    int(self._len[k]),
                    int(learner.steps[k]),
                    bool(self._success[k]),
                )
            )
            self._start_episode(k)
        if learner.ready:
            learner.update()
        return records

    def run(self, steps: int, on_step: Callable[[list[EpisodeRecord]], None] | None = None) -> list[EpisodeRecord]:
        """steps env steps per member; on_step sees each step's finished episodes (for logs and progress)."""
        history: list[EpisodeRecord] = []
        for _ in range(steps):
            records = self.step()
            history.extend(records)
            if on_step is not None:
                on_step(records)
        return history
