"""The task the sim runs, as other nodes learn it: the latched sim/task topic, the one owner of its meaning.

The selection is latched by the selector alone, so a selector that restarts must publish it again, and it
must be the task the graph is running, not its start-up one. The sim therefore republishes, latched, the
selection it follows (pacman_msgs/CommitteeSelection on sim/task: the task it runs, under a user's label
with its parameters, the member it takes actions from and the selection's sequence); before its first
selection the member is ``NO_MEMBER``. A restarted selector gets it on joining (``following_task``) and
resumes from it. Nothing here travels on /diagnostics, which is for monitoring only.
"""

from __future__ import annotations

from dataclasses import dataclass

from pacman_msgs.msg import CommitteeSelection
from pacman_ros.nodes.wire import from_wire, to_wire
from pacman_ros.tasks.family import Task, TaskFamily

NO_MEMBER = -1  # the member on sim/task before the sim follows any selection


@dataclass(frozen=True)
class FollowedTask:
    """What the sim says about the task it follows."""

    task_id: str  # "" while it follows no selection yet
    params: list[float] | None  # a labelled task's parameters; None for a task its id names


def sim_task_message(task: Task, gate: int | None, sequence: int) -> CommitteeSelection:
    """The sim's side: what it publishes on sim/task after its start and after each selection it takes."""
    msg = CommitteeSelection(task_id=task.task_id, member=NO_MEMBER if gate is None else gate, sequence=sequence)
    msg.parameters = to_wire(task.params)
    return msg


def following_task(family: TaskFamily, msg: CommitteeSelection) -> FollowedTask:
    """The selector's side: the task a sim/task message names (a label keeps its parameters, which alone say
    what the task is; a task id of the family is resolved from the id)."""
    if msg.member == NO_MEMBER:
        return FollowedTask("", None)
    params = from_wire(msg.parameters).tolist() if family.is_label(msg.task_id) else None
    return FollowedTask(msg.task_id, params)
