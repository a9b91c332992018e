"""Meta-World v3 tasks behind one live environment that switches between them.

Each Meta-World task is its own MuJoCo model, so switching task swaps the inner environment (built once
per task and kept, so switching back is instant) and needs a reset. Goals are randomised per episode the
way Meta-World's MT benchmarks do, but from the environment's own seeded generator rather than the global
numpy state, so a seed fixes every goal. Built one task at a time: metaworld.MT50() takes about 30 s.
"""

from __future__ import annotations

import math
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

    def snapshot(self) -> tuple[dict[str, Any], np.ndarray]:
        """Adds Meta-World's Python-side episode state: every plain number and numeric array on the task's
        environment (the goal vector its reset drew, the path length, the previous frame, the per-episode
        reward constants some tasks compute at reset from stale kinematics, so that a replayed reset cannot
        recompute them)."""
        fields, state = super().snapshot()
        if not self._needs_reset:
            fields["metaworld"] = _numeric_attributes(self.sawyer_env)
        return fields, state

    def restore(self, fields: dict[str, Any], state: np.ndarray) -> None:
        """Replay the episode's reset with its saved goal vector (which places the task's bodies and sites in
        the model), set the saved attributes back, then the MuJoCo state: bit for bit on all 50 tasks (tested).

        A snapshot without those attributes (written before they were saved) continues its episode from the
        saved physics with a goal drawn afresh.
        """
        if not fields["needs_reset"]:
            env = self.sawyer_env
            episode = fields.get("metaworld")
            if episode is not None:
                env._last_rand_vec = _attribute_value(episode["_last_rand_vec"])
                env._freeze_rand_vec = True  # the reset reuses the saved goal instead of drawing one
            try:
                env.reset()
            finally:
                env._freeze_rand_vec = False
            for name, value in (episode or {"curr_path_length": fields["elapsed"]}).items():
                setattr(env, name, _attribute_value(value))
        super().restore(fields, state)

    @property
    def sawyer_env(self) -> SawyerXYZEnv:
        """The current task's Meta-World environment."""
        return cast(SawyerXYZEnv, self.env)

    def close(self) -> None:
        for env in self._envs.values():
            env.close()
        self._envs.clear()


def _numeric_attributes(env: SawyerXYZEnv) -> dict[str, Any]:
    """env's attributes that are finite numbers or small numeric arrays, as JSON ([dtype, shape, values] for
    an array); the rest (models, spaces, callables, strings, live views) a replayed reset rebuilds."""
    out: dict[str, Any] = {}
    for name, value in vars(env).items():
        if isinstance(value, (bool, int, float)) and not isinstance(value, np.generic):
            if isinstance(value, bool) or math.isfinite(value):
                out[name] = value
        elif isinstance(value, (np.ndarray, np.generic)) and value.dtype.kind in "biuf" and value.size <= 4096:
            array = np.asarray(value)
            if np.isfinite(array).all() and not _views_mujoco(array):
                out[name] = [array.dtype.str, list(array.shape), array.ravel().tolist()]
    return out


def _attribute_value(doc: Any) -> Any:
    """Inverse of one _numeric_attributes entry."""
    if isinstance(doc, list):
        dtype, shape, values = doc
        return np.asarray(values, dtype=np.dtype(dtype)).reshape(shape)
    return doc


def _views_mujoco(array: np.ndarray) -> bool:
    """True for a view into MuJoCo's data, which moves with the simulation: pick-place's "initial" pad
    positions are such views, and the replayed reset makes them again where a saved copy would freeze them."""
    owner = array
    while isinstance(owner.base, np.ndarray):
        owner = owner.base
    return owner.base is not None
