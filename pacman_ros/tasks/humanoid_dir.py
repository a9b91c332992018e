"""Humanoid direction: walk along a target direction in the plane; the parameter is (cos, sin) of its angle.

(cos, sin) rather than the angle itself so that distances mean something: 359 and 1 degrees are close.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

import numpy as np

from pacman_ros.tasks.family import DescriptorError, Task, TaskFamily, quoted

_ID = re.compile(r"^dir_(\d{1,3})$")
_UNIT_TOLERANCE = 1e-3  # how far |(cos, sin)| may stray from 1 (float32 senders, rounding) before it is refused


def direction_task_id(degrees: float) -> str:
    """Ids carry the angle in whole degrees, 0 to 359."""
    return f"dir_{int(round(degrees)) % 360:03d}"


class HumanoidDirFamily(TaskFamily):
    """Directions in whole degrees drawn with one seed; test directions never repeat a training one."""

    name = "humanoid_dir"
    param_dim = 2
    has_success = False
    max_episode_steps = 200
    obs_dim = 348  # Gymnasium Humanoid-v5
    control_period_s = 0.015  # Humanoid-v5: timestep 0.003 x frame_skip 5
    action_dim = 17
    env_class = "pacman_ros.sim.humanoid_dir:HumanoidDirEnv"
    param_low = -1.0
    param_high = 1.0
    labels_tasks = True

    def __init__(self, n_train: int = 30, n_test: int = 20, seed: int = 0) -> None:
        if n_train < 1 or n_test < 0 or n_train + n_test > 360:
            raise ValueError(f"need n_train >= 1, n_test >= 0 and at most 360 in all; got {n_train}, {n_test}")
        degrees = np.random.default_rng(seed).permutation(360)[: n_train + n_test]
        self.seed = seed
        self._train = [self._make(int(d)) for d in degrees[:n_train]]
        self._test = [self._make(int(d)) for d in degrees[n_train:]]

    @staticmethod
    def _make(degrees: int) -> Task:
        angle = math.radians(degrees)
        return Task(
            direction_task_id(degrees), np.array([math.cos(angle), math.sin(angle)]), f"walk towards {degrees} degrees"
        )

    def names_task(self, task_id: str) -> bool:
        """Every id that starts like one of the family's ("dir_", any case) is its to parse, never a label."""
        return task_id.lower().startswith("dir_")

    def get_task(self, task_id: str) -> Task:
        """A task for any "dir_<degrees>" id with whole degrees in [0, 360) (the family is continuous)."""
        match = _ID.match(task_id)
        if match is None or int(match.group(1)) >= 360:
            raise DescriptorError(
                f"unknown task id {quoted(task_id)} for {self.name!r}: expected 'dir_<degrees>' with degrees 0 to 359, "
                "e.g. 'dir_090' (an id of your own labels a task only when given with its parameters)"
            )
        return self._make(int(match.group(1)))

    def check_params(self, params: Sequence[float] | np.ndarray) -> np.ndarray:
        theta = super().check_params(params)
        norm = float(np.linalg.norm(theta))
        if abs(norm - 1.0) > _UNIT_TOLERANCE:
            raise DescriptorError(
                f"parameters for {self.name!r} must be (cos a, sin a), a unit vector; got length {norm:.6g}"
            )
        return theta / norm

    def task_from_params(self, params: np.ndarray, description: str = "") -> Task:
        degrees = math.degrees(math.atan2(params[1], params[0])) % 360.0
        return Task(direction_task_id(degrees), params, description or f"walk towards {degrees:.1f} degrees")

    def check_task(self, task: Task) -> Task:
        """Valid params and an id that names the same direction (to the id's whole degree), or a user's label:
        the env reports the id."""
        super().check_task(task)
        if self.is_label(task.task_id):
            return task
        self.get_task(task.task_id)  # DescriptorError unless the id is 'dir_<degrees>'
        named = int(_ID.match(task.task_id).group(1))  # type: ignore[union-attr]
        degrees = math.degrees(math.atan2(task.params[1], task.params[0]))
        off = (degrees - named + 180.0) % 360.0 - 180.0
        if abs(off) > 0.5 + 1e-9:
            raise DescriptorError(
                f"task id {quoted(task.task_id)} of {self.name!r} names {named} degrees but its params point to "
                f"{degrees % 360.0:.1f}: expected an id and params that agree (as resolve() builds them)"
            )
        return task

    def direction(self, task: Task) -> np.ndarray:
        """The unit vector of a task's direction."""
        return self.check_task(task).params.copy()
