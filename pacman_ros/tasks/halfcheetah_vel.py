"""HalfCheetahVel: run at a target forward velocity in [0, 3] (the paper's one-parameter benchmark), and
HalfCheetahFwdBack: the same at a target in [-3, 3], forward and backward, tasks that conflict."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

import numpy as np

from pacman_ros.tasks.family import DescriptorError, Task, TaskFamily, quoted

_ID = re.compile(r"^vel_(-?\d+(?:\.\d+)?)$")  # a sign only where the range has negative targets
_ID_RESOLUTION = 1e-3  # m/s: ids carry the target to 3 decimals, so a task's target may be up to half of it off


def velocity_task_id(target: float) -> str:
    """Task ids carry the target at 1 mm/s resolution, so an id and its parameter always agree."""
    return f"vel_{round(target, 3) + 0.0:.3f}"  # + 0.0: -0.0004 is vel_0.000, not vel_-0.000


def _sample_targets(rng: np.random.Generator, n: int, low: float, high: float, taken: set[str]) -> list[float]:
    """n distinct targets (at id resolution) that are not already taken."""
    targets: list[float] = []
    while len(targets) < n:
        value = round(float(rng.uniform(low, high)), 3)
        task_id = velocity_task_id(value)
        if task_id not in taken:
            taken.add(task_id)
            targets.append(value)
    return targets


class HalfCheetahVelFamily(TaskFamily):
    """Target velocities drawn uniformly from [0, 3] with one seed; test targets never repeat a training one."""

    name = "halfcheetah_vel"
    param_dim = 1
    has_success = False
    max_episode_steps = 200
    obs_dim = 17  # Gymnasium HalfCheetah-v5
    control_period_s = 0.05  # HalfCheetah-v5: timestep 0.01 x frame_skip 5
    action_dim = 6
    env_class = "pacman_ros.sim.halfcheetah_vel:HalfCheetahVelEnv"
    param_low = 0.0
    param_high = 3.0
    labels_tasks = True
    ctrl_cost_weight = 0.05

    def __init__(self, n_train: int = 30, n_test: int = 20, seed: int = 0) -> None:
        if n_train < 1 or n_test < 0:
            raise ValueError(f"need n_train >= 1 and n_test >= 0; got {n_train}, {n_test}")
        rng = np.random.default_rng(seed)
        taken: set[str] = set()
        train = _sample_targets(rng, n_train, self.param_low, self.param_high, taken)
        test = _sample_targets(rng, n_test, self.param_low, self.param_high, taken)
        self.seed = seed
        self._train = [self._make(v) for v in train]
        self._test = [self._make(v) for v in test]

    def _make(self, target: float, description: str = "") -> Task:
        way = "forward" if target >= 0 else "backward"
        text = description or f"run {way} at {abs(target):.3f} m/s"
        return Task(velocity_task_id(target), np.array([target + 0.0]), text)

    def names_task(self, task_id: str) -> bool:
        """Every id that starts like one of the family's ("vel_", any case) is its to parse, never a label."""
        return task_id.lower().startswith("vel_")

    def get_task(self, task_id: str) -> Task:
        """A known task, or any in-range target written as "vel_<m/s>" (the family is continuous)."""
        match = _ID.match(task_id)
        if match is None or (self.param_low is not None and self.param_low >= 0 and "-" in task_id):
            raise DescriptorError(
                f"unknown task id {quoted(task_id)} for {self.name!r}: expected 'vel_<target>' with target in "
                f"[{self.param_low:g}, {self.param_high:g}], e.g. 'vel_1.250' (an id of your own labels a task only "
                "when given with its parameters)"
            )
        target = float(self.check_params([float(match.group(1))])[0])
        for task in self.tasks("all"):
            if task.task_id == velocity_task_id(target):
                return task
        return self._make(round(target, 3))

    def task_from_params(self, params: np.ndarray, description: str = "") -> Task:
        target = float(params[0])
        for task in self.tasks("all"):
            if task.params[0] == target:
                return task
        return self._make(target, description)

    def ball_tasks(self, center: Sequence[float] | np.ndarray, epsilon: float, n: int) -> list[Task]:
        """n targets evenly spaced over [center - epsilon, center + epsilon] within the range, at id resolution."""
        c = float(self.check_params(center)[0])
        if not (epsilon > 0 and n >= 1):
            raise ValueError(f"need epsilon > 0 and n >= 1; got {epsilon}, {n}")
        low, high = max(self.param_low, c - epsilon), min(self.param_high, c + epsilon)
        targets: set[float] = set()
        for v in np.linspace(low, high, n):
            v = min(max(round(float(v), 3), self.param_low), self.param_high)
            if abs(v - c) > epsilon:  # rounding (or float error at the edge) stepped out: one id step back in
                v = round(v - math.copysign(_ID_RESOLUTION, v - c), 3)
            targets.add(v)
        return [self.task_from_params(np.array([v])) for v in sorted(targets)]

    def check_task(self, task: Task) -> Task:
        """Valid params and an id that names the same target (to the id's 1 mm/s), or a user's label: the env
        reports the id."""
        super().check_task(task)
        if self.is_label(task.task_id):
            return task
        named = float(self.get_task(task.task_id).params[0])
        target = float(task.params[0])
        if abs(named - target) > _ID_RESOLUTION / 2 + 1e-9:
            raise DescriptorError(
                f"task id {quoted(task.task_id)} of {self.name!r} names target {named:.3f} m/s but its params say "
                f"{target:.6g}: expected an id and params that agree (as resolve() builds them)"
            )
        return task

    def target_velocity(self, task: Task) -> float:
        """The target in m/s of a task of this family."""
        return float(self.check_task(task).params[0])


class HalfCheetahFwdBackFamily(HalfCheetahVelFamily):
    """Target velocities in [-3, 3]: running backward and running forward need opposite gaits, so one policy
    for all of them suffers the negative transfer a committee is meant to avoid. Same reward, episode length,
    split sizes and simulator as HalfCheetahVel; ids carry the sign (``vel_-1.250``)."""

    name = "halfcheetah_fwdback"
    param_low = -3.0
    param_high = 3.0
