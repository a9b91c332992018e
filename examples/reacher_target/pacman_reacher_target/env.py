"""The ReacherTarget environment: Gymnasium's MuJoCo Reacher-v5 with the target the task's, not drawn at reset."""

from __future__ import annotations

from typing import cast

import numpy as np
from gymnasium.envs.mujoco.reacher_v5 import ReacherEnv

from pacman_ros.sim.env import TaskEnv
from pacman_ros.tasks.family import Task, TaskFamily


class _PlacedTargetReacher(ReacherEnv):
    """Reacher-v5 whose reset keeps the target at ``goal`` (the arm's start is still drawn as in Reacher-v5)."""

    def __init__(self) -> None:
        super().__init__()
        self.goal = np.zeros(2)

    def reset_model(self) -> np.ndarray:
        qpos = self.init_qpos + self.np_random.uniform(low=-0.1, high=0.1, size=self.model.nq)
        qvel = self.init_qvel + self.np_random.uniform(low=-0.005, high=0.005, size=self.model.nv)
        qpos[-2:], qvel[-2:] = self.goal, 0.0  # the target's two slide joints, at rest
        self.set_state(qpos, qvel)
        return cast(np.ndarray, self._get_obs())


class ReacherTargetEnv(TaskEnv):
    """reward = Reacher-v5's: -|fingertip - target| - |a|^2; a new target moves at once, in the running episode."""

    def __init__(self, family: TaskFamily, task: Task, seed: int | None = None) -> None:
        super().__init__(_PlacedTargetReacher(), family, task, seed)
        self._apply_task(self.task)

    def _apply_task(self, task: Task) -> bool:
        reacher = cast(_PlacedTargetReacher, self.mujoco_env)
        reacher.goal = task.params.copy()
        reacher.data.qpos[-2:] = task.params  # the next step already scores the new target: no reset needed
        reacher.data.qvel[-2:] = 0.0
        return False
