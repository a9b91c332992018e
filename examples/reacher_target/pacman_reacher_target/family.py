"""ReacherTarget: reach a target position in the plane; the task's two parameters are the target (x, y) in metres.

The smallest family the contract allows (docs/tasks.md): class attributes that describe the parameter
space and the simulator, the two splits built in ``__init__``, and ``task_from_params``; ``check_task`` adds
one rule, that a known id comes with its own target. Everything else (ids, labels, splits, descriptor
resolution and its refusals) is ``TaskFamily``'s default.
"""

from __future__ import annotations

import math

import numpy as np

from pacman_ros.tasks.family import DescriptorError, Task, TaskFamily, quoted

REACH_M = (0.05, 0.2)  # targets lie in this ring around the arm's base (its two links reach 0.21 m)


class ReacherTargetFamily(TaskFamily):
    """Targets drawn uniformly over the ring with one seed; ids ``target_00`` .. in train-then-test order."""

    name = "reacher_target"  # the entry point's name: pyproject.toml registers the family under it
    param_dim = 2
    has_success = False
    max_episode_steps = 50  # Gymnasium's Reacher-v5 episode
    obs_dim = 10  # Reacher-v5's observation (it includes the target)
    action_dim = 2  # torques of the two hinges
    env_class = "pacman_reacher_target.env:ReacherTargetEnv"  # imported only where an environment is built
    param_low = -REACH_M[1]  # the same bounds for both coordinates; a target in a corner is far, not invalid
    param_high = REACH_M[1]
    labels_tasks = True  # continuous: an id the family does not know, given with a target, is the user's label

    def __init__(self, n_train: int = 30, n_test: int = 20, seed: int = 0) -> None:
        if n_train < 1 or n_test < 0:
            raise ValueError(f"need n_train >= 1 and n_test >= 0; got {n_train}, {n_test}")
        rng = np.random.default_rng(seed)
        n = n_train + n_test
        radius = np.sqrt(rng.uniform(REACH_M[0] ** 2, REACH_M[1] ** 2, n))  # uniform over the ring's area
        angle = rng.uniform(-math.pi, math.pi, n)
        targets = np.round(np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1), 3)
        tasks = [Task(f"target_{i:02d}", xy, _describe(xy)) for i, xy in enumerate(targets)]
        self._train, self._test = tasks[:n_train], tasks[n_train:]

    def task_from_params(self, params: np.ndarray, description: str = "") -> Task:
        """The known task at exactly this target, else a new one whose id carries the target to the millimetre."""
        for task in self.tasks("all"):
            if np.array_equal(task.params, params):
                return task
        return Task(f"target_{params[0]:+.3f}_{params[1]:+.3f}", params, description or _describe(params))

    def check_task(self, task: Task) -> Task:
        """Valid params, and a known id only with its own target (an id the family does not know is a label)."""
        super().check_task(task)
        if self.names_task(task.task_id):
            known = self.get_task(task.task_id).params
            if not np.array_equal(known, task.params):
                raise DescriptorError(
                    f"task id {quoted(task.task_id)} of {self.name!r} is the target {_xy(known)} but its params say "
                    f"{_xy(task.params)}: expected an id and params that agree (as resolve() builds them)"
                )
        return task


def _xy(xy: np.ndarray) -> str:
    return f"({xy[0]:+.3f}, {xy[1]:+.3f}) m"


def _describe(xy: np.ndarray) -> str:
    return f"reach the target at {_xy(xy)}"
