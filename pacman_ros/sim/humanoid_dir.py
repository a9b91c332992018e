"""Gymnasium Humanoid-v5 rewarded for centre-of-mass velocity along a direction that can change while it runs."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.envs.mujoco.humanoid_v5 import HumanoidEnv

from pacman_ros.sim.env import TASK_VELOCITY, TaskEnv
from pacman_ros.tasks.family import Task
from pacman_ros.tasks.humanoid_dir import HumanoidDirFamily


class HumanoidDirEnv(TaskEnv):
    """reward = v_com . (cos a, sin a) + alive bonus - control cost (Humanoid-v5's own bonus and cost)."""

    def __init__(self, family: HumanoidDirFamily, task: Task, seed: int | None = None) -> None:
        super().__init__(HumanoidEnv(), family, task, seed)
        self._direction = self.task.params.copy()

    def _apply_task(self, task: Task) -> bool:
        self._direction = task.params.copy()
        return False

    def _task_reward(self, action: np.ndarray, reward: float, info: dict[str, Any]) -> float:
        velocity = np.array([info["x_velocity"], info["y_velocity"]], dtype=np.float64)
        along = float(velocity @ self._direction)
        info[TASK_VELOCITY] = along
        return along + float(info["reward_survive"]) + float(info["reward_ctrl"])
