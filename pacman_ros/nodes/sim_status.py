"""The sim's status on /diagnostics, as far as other nodes read it: the one owner of those keys.

A restarted selector learns the task the graph is running from the sim's periodic status (its own
latched selection died with it). The sim writes these keys, the selector reads them through
``following_task``; neither spells them out itself. A task under a user's label also carries its
parameters: the label alone names no task of the family.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from pacman_ros.tasks.family import Task, TaskFamily

TASK_KEY = "task_id"  # the task the sim runs
PARAMS_KEY = "task_parameters"  # a labelled task's parameters, space-separated, each as repr() writes it (exact)
MEMBER_KEY = "selected_member"  # the member it takes actions from; NO_MEMBER before the first selection
NO_MEMBER = str(None)  # how Diagnostics writes "no member" (values are str()-ed)


@dataclass(frozen=True)
class FollowedTask:
    """What a sim's status says about the task it follows."""

    task_id: str  # "" while it follows no selection yet
    params: list[float] | None  # a labelled task's parameters; None for a task its id names


def sim_status_values(family: TaskFamily, task: Task, gate: int | None) -> dict[str, object]:
    """The sim's part of the contract, to merge into its status values."""
    values: dict[str, object] = {TASK_KEY: task.task_id, MEMBER_KEY: gate}
    if family.is_label(task.task_id):
        values[PARAMS_KEY] = " ".join(repr(float(x)) for x in task.params)
    return values


def following_task(values: Mapping[str, str]) -> FollowedTask | None:
    """From one status's key/values: the task of the selection a sim follows, or None if the status is not a
    sim's. Parameters that do not parse are left out (resolving the label alone then says why it fails)."""
    if MEMBER_KEY not in values or TASK_KEY not in values:
        return None
    if values[MEMBER_KEY] == NO_MEMBER:
        return FollowedTask("", None)
    try:
        params = [float(x) for x in values[PARAMS_KEY].split()] if PARAMS_KEY in values else None
    except ValueError:
        params = None
    return FollowedTask(values[TASK_KEY], params)
