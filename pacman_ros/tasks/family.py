"""Task families: named sets of MDPs that share state and action spaces and differ by a parameter vector.

A family knows its parameter space (dimension and valid range), its training and test tasks, and how
a task descriptor (an id, a parameter vector or a description in words) turns into one validated
task. It knows nothing of ROS and imports no simulator: ``pacman_ros.sim`` builds the environment for a task.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

TASK_SPLITS = ("train", "test")  # the split a task belongs to (what a committee manifest records)
SPLITS = (*TASK_SPLITS, "all")  # what a caller may ask for
MAX_DESCRIPTION_CHARS = 4096  # far above any real task description; the text model reads only ~256 word pieces
MAX_QUOTED_CHARS = 64  # how much of a caller's text a refusal repeats (refusals are logged and published)
MAX_LABEL_CHARS = 64  # a user's label for a task rides on every selection, episode result and log line


def quoted(text: str) -> str:
    """repr() of a caller's text, cut to a short prefix: a refusal must not echo a megabyte into every log."""
    if len(text) <= MAX_QUOTED_CHARS:
        return repr(text)
    return f"{text[:MAX_QUOTED_CHARS]!r}... ({len(text)} characters)"


class DescriptorError(ValueError):
    """A task descriptor that does not describe a task of the family; the message says what was expected."""


@dataclass(frozen=True, eq=False)
class Task:
    """One MDP of a family: a stable id and its parameter vector (read-only, so a task can be shared safely)."""

    task_id: str
    params: np.ndarray
    description: str = ""

    def __post_init__(self) -> None:
        params = np.array(self.params, dtype=np.float64).reshape(-1)
        params.setflags(write=False)
        object.__setattr__(self, "params", params)

    def __repr__(self) -> str:
        shown = np.array2string(self.params[:4], precision=3, separator=", ")
        more = "" if self.params.size <= 4 else f" ... ({self.params.size} values)"
        return f"Task({self.task_id!r}, params={shown}{more})"


class TaskFamily(ABC):
    """Abstract base of every family: the training, test and descriptor-resolution interface.

    Subclasses fill ``name``, ``param_dim``, ``has_success``, ``max_episode_steps``, the simulator's
    ``obs_dim`` and ``action_dim`` (so that loading a member checks its shapes without building a
    simulator), ``env_class`` (the "module:class" of its ``pacman_ros.sim`` environment, imported only
    when one is built), the bounds of the parameter space (``param_low`` / ``param_high``, ``None``
    where unbounded) and, in ``__init__``, the training and test tasks (``_train`` / ``_test``, fixed
    order, disjoint).
    """

    name: str
    param_dim: int
    has_success: bool
    max_episode_steps: int
    obs_dim: int
    action_dim: int
    env_class: str
    param_low: float | None = None
    param_high: float | None = None
    # Seconds of simulated time per env step, the control period the members are trained at (a deployment's
    # rate must match it); None where a family does not say, and then nothing checks the rate.
    control_period_s: float | None = None
    labels_tasks: bool = (
        False  # parametric families: an id the family does not know, given with parameters, labels them
    )
    _train: list[Task]
    _test: list[Task]

    def tasks(self, split: str = "train") -> list[Task]:
        """The tasks of one split: "train", "test" or "all" (train then test)."""
        if split == "train":
            return list(self._train)
        if split == "test":
            return list(self._test)
        if split == "all":
            return self._train + self._test
        raise DescriptorError(f"split must be one of {', '.join(SPLITS)}; got {quoted(split)}")

    def split_of(self, task_id: str) -> str:
        """ "train" or "test" for a known task, "" for a task outside both splits."""
        if any(t.task_id == task_id for t in self._train):
            return "train"
        if any(t.task_id == task_id for t in self._test):
            return "test"
        return ""

    def names_task(self, task_id: str) -> bool:
        """Whether the id lies in the family's own id space (known, or malformed in it), so it is no user label."""
        return any(t.task_id == task_id for t in self.tasks("all"))

    def is_label(self, task_id: str) -> bool:
        """Whether a task's id is a user's label for its parameters rather than an id of the family."""
        return self.labels_tasks and bool(task_id) and not self.names_task(task_id)

    def check_label(self, label: str) -> str:
        """The label itself if it is short, printable and without outer whitespace (it is logged and published)."""
        if len(label) > MAX_LABEL_CHARS or label != label.strip() or not label.isprintable():
            raise DescriptorError(
                f"task label {quoted(label)} for {self.name!r} must be at most {MAX_LABEL_CHARS} printable "
                "characters without leading or trailing whitespace"
            )
        return label

    def get_task(self, task_id: str) -> Task:
        """The known task with this id; DescriptorError listing some known ids otherwise."""
        for task in self.tasks("all"):
            if task.task_id == task_id:
                return task
        known = [t.task_id for t in self.tasks("all")]
        shown = ", ".join(known[:6]) + (", ..." if len(known) > 6 else "")
        raise DescriptorError(f"unknown task id {quoted(task_id)} for family {self.name!r}; expected one of: {shown}")

    def resolve(
        self, task_id: str = "", params: Sequence[float] | np.ndarray | None = None, description: str = ""
    ) -> Task:
        """The task a descriptor names, by priority: task_id, then params, then description.

        An id given with parameters must agree with them (the family's check_task decides); in a family that
        labels tasks, an id it does not know is the user's label for the parameters' task. Validates
        dimension, finiteness and range, and the length of a description that would be kept or embedded
        (MAX_DESCRIPTION_CHARS); never changes any state. Raises DescriptorError.
        """
        if task_id and params is not None and _carries_values(params):
            if self.is_label(task_id):
                label = self.check_label(task_id)
                task = self.task_from_params(self.check_params(params), self.check_description(description))
                return Task(label, task.params, task.description)
            named = self.get_task(task_id)
            task = self.task_from_params(self.check_params(params), self.check_description(description))
            if task.task_id == named.task_id:
                return task
            return self.check_task(Task(named.task_id, task.params, description or named.description))
        if task_id:
            return self.get_task(task_id)
        if params is not None and _carries_values(params):
            theta = self.check_params(params)
            return self.task_from_params(theta, self.check_description(description))
        if description.strip():
            return self.task_from_description(description.strip())
        raise DescriptorError(
            f"empty task descriptor for family {self.name!r}: expected a task_id, "
            f"{self.param_dim} parameter(s) or a description"
        )

    def check_params(self, params: Sequence[float] | np.ndarray) -> np.ndarray:
        """The parameters as a float64 vector, after checking shape, finiteness and range."""
        try:
            theta = np.asarray(params, dtype=np.float64)
        except (TypeError, ValueError):  # ragged, or not numbers (numpy's message would quote the input)
            raise DescriptorError(
                f"family {self.name!r} expects {self.param_dim} parameter(s), a flat sequence of numbers; "
                f"got a {type(params).__name__} that is ragged or not numeric"
            ) from None
        if theta.ndim != 1 or theta.shape[0] != self.param_dim:
            raise DescriptorError(
                f"family {self.name!r} expects {self.param_dim} parameter(s); got shape {tuple(theta.shape)}"
            )
        if not np.all(np.isfinite(theta)):
            raise DescriptorError(f"parameters for {self.name!r} must be finite; got NaN or inf")
        low = -math.inf if self.param_low is None else self.param_low
        high = math.inf if self.param_high is None else self.param_high
        if np.any(theta < low) or np.any(theta > high):
            raise DescriptorError(
                f"parameters for {self.name!r} must lie in [{low}, {high}]; "
                f"got min {theta.min():.6g}, max {theta.max():.6g}"
            )
        return theta

    def check_description(self, description: str) -> str:
        """The description itself if it is short enough to keep on a Task or to embed."""
        if len(description) > MAX_DESCRIPTION_CHARS:
            raise DescriptorError(
                f"a description for {self.name!r} must be at most {MAX_DESCRIPTION_CHARS} characters; "
                f"got {len(description)}"
            )
        return description

    def check_task(self, task: Task) -> Task:
        """The task itself if it belongs to this family (valid params; a known id where ids matter)."""
        if not isinstance(task, Task):
            raise DescriptorError(f"expected a Task of family {self.name!r}; got {type(task).__name__}")
        self.check_params(task.params)
        return task

    @abstractmethod
    def task_from_params(self, params: np.ndarray, description: str = "") -> Task:
        """A task for already-checked parameters (a new one where the family is continuous)."""

    def task_from_description(self, description: str) -> Task:
        """A task from words; only families with a text embedder support it."""
        raise DescriptorError(
            f"family {self.name!r} has no text embedder: expected a task_id or {self.param_dim} parameter(s), "
            "not a description"
        )

    def ball_tasks(self, center: Sequence[float] | np.ndarray, epsilon: float, n: int) -> list[Task]:
        """n tasks spread over the epsilon-ball around ``center`` (inside the family's range), for a member to
        train on its whole ball, held-out tasks near its edge included. Only continuous families have them."""
        raise DescriptorError(
            f"family {self.name!r} has no continuous task space to spread tasks over an "
            "epsilon-ball: train on its tasks only"
        )

    def params_matrix(self, split: str = "train") -> np.ndarray:
        """The parameters of one split stacked as an (n, param_dim) float64 array (what a cover is built on)."""
        tasks = self.tasks(split)
        if not tasks:
            return np.zeros((0, self.param_dim))
        return np.stack([t.params for t in tasks])

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(name={self.name!r}, param_dim={self.param_dim}, "
            f"train={len(self._train)}, test={len(self._test)})"
        )


def _carries_values(params: Any) -> bool:
    """Whether a descriptor's params field holds anything: empty means "no parameters, read on"; a ragged
    list has no size for numpy, but it is not empty, so check_params gets to say what was expected."""
    try:
        return np.size(params) > 0
    except ValueError:
        return True
