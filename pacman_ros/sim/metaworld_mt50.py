"""Meta-World v3 tasks behind one live environment that switches between them.

Each Meta-World task is its own MuJoCo model, so switching task swaps the inner environment (built once
per task and kept, so switching back is instant) and needs a reset. Goals are randomised per episode the
way Meta-World's MT benchmarks do, but from the environment's own seeded generator rather than the global
numpy state, so a seed fixes every goal. Built one task at a time: metaworld.MT50() takes about 30 s.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
from gymnasium.spaces import Box
from metaworld.env_dict import ALL_V3_ENVIRONMENTS
from metaworld.sawyer_xyz_env import SawyerXYZEnv

from pacman_ros.sim.env import TaskEnv
from pacman_ros.tasks.family import Task
from pacman_ros.tasks.metaworld_mt50 import MetaWorldMT50Family

_GOAL = slice(36, 39)  # the goal position closes a Meta-World observation


def build_task_env(name: str, seed: int | None) -> SawyerXYZEnv:
    """One Meta-World v3 environment configured as in MT50: goal visible, a fresh seeded goal at each reset.

    These are the settings Meta-World's own benchmark construction applies to its environments before
    sampling goals; set directly so that no task data goes through pickle.
    """
    env = ALL_V3_ENVIRONMENTS[name]()
    env._partially_observable = False  # MT benchmarks show the goal in the observation
    env.__dict__.pop("sawyer_observation_space", None)  # a cached_property: recompute with the goal bounds
    env.observation_space = env.sawyer_observation_space
    env._freeze_rand_vec = False  # a new goal and object placement at every reset ...
    env.seeded_rand_vec = True  # ... drawn from env.np_random, not numpy's global generator
    env._set_task_inner()
    env._set_task_called = True
    if seed is not None:
        env.seed(seed)
    return env


def _common_observation_space(env: SawyerXYZEnv) -> Box:
    """The same Box for all 50 tasks: their goal bounds differ, so the goal coordinates are left unbounded."""
    space = cast(Box, env.observation_space)
    low = space.low.astype(np.float64).copy()
    high = space.high.astype(np.float64).copy()
    low[_GOAL], high[_GOAL] = -np.inf, np.inf
    return Box(low, high, dtype=np.float64)


class MetaWorldMT50Env(TaskEnv):
    """All 50 Meta-World tasks in one TaskEnv; info["success"] is Meta-World's own success flag."""

    def __init__(self, family: MetaWorldMT50Family, task: Task, seed: int | None = None) -> None:
        family.check_task(task)
        inner = build_task_env(task.task_id, seed)
        self._envs: dict[str, SawyerXYZEnv] = {task.task_id: inner}
        super().__init__(inner, family, task, seed)
        self.observation_space = _common_observation_space(inner)

    def _apply_task(self, task: Task) -> bool:
        if task.task_id == self.task.task_id:
            return False
        # Seed the next task's environment from the current one's generator: one seed fixes the whole run.
        child_seed = int(self.env.unwrapped.np_random.integers(2**31 - 1))
        target = self._envs.get(task.task_id)
        if target is None:
            target = build_task_env(task.task_id, child_seed)
            self._envs[task.task_id] = target
        else:
            target.seed(child_seed)
        self.env = target
        return True

    def _reset_inner(self, seed: int | None, options: dict[str, Any] | None) -> tuple[np.ndarray, dict[str, Any]]:
        # Meta-World's reset() ignores its seed argument; seed() is its way to seed the goal sampling.
        if seed is not None:
            self.sawyer_env.seed(seed)
        return self.env.reset()

    @property
    def sawyer_env(self) -> SawyerXYZEnv:
        """The current task's Meta-World environment."""
        return cast(SawyerXYZEnv, self.env)

    def close(self) -> None:
        for env in self._envs.values():
            env.close()
        self._envs.clear()
