"""Gymnasium HalfCheetah-v5 scored against a target velocity that can change while it runs."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.envs.mujoco.half_cheetah_v5 import HalfCheetahEnv

from pacman_ros.sim.env import TASK_VELOCITY, TaskEnv
from pacman_ros.tasks.family import Task
from pacman_ros.tasks.halfcheetah_vel import HalfCheetahVelFamily


class HalfCheetahVelEnv(TaskEnv):
    """reward = -|forward velocity - target| - 0.05 * ||a||^2; a new target applies from the next step."""

    family: HalfCheetahVelFamily

    def __init__(self, family: HalfCheetahVelFamily, task: Task, seed: int | None = None) -> None:
        # The class directly, not gymnasium.make: no checker wrappers on the hot path, and cheap to build.
        super().__init__(HalfCheetahEnv(), family, task, seed)
        self._target = float(self.task.params[0])

    def _apply_task(self, task: Task) -> bool:
        self._target = float(task.params[0])
        return False

    def _task_reward(self, action: np.ndarray, reward: float, info: dict[str, Any]) -> float:
        velocity = float(info["x_velocity"])
        ctrl_cost = self.family.ctrl_cost_weight * float(action @ action)
        info[TASK_VELOCITY] = velocity
        info["target_velocity"] = self._target
        info["reward_velocity"] = -abs(velocity - self._target)
        info["reward_ctrl"] = -ctrl_cost
        return -abs(velocity - self._target) - ctrl_cost
