"""pacman-selector: maps each task descriptor to the committee member that serves it.

A thin adapter: the task family resolves the descriptor (task id, parameters, or a description it
embeds) and the committee manifest's cover picks the member (nearest representative in the
manifest's norm; ``covered`` says whether it lies within epsilon). The node publishes the answer on
/pacman/selection, latched, with a sequence that grows by one per selection. Descriptors come on the
latched /pacman/task topic, or through the pacman/select_task service (pacman_msgs/srv/SelectTask), which
answers with the selection or the reason for a refusal. A descriptor that does not describe a task is
refused: the reason is logged, answered to a service caller and published on /diagnostics (for
monitoring), and the current selection stays. A selector restarted in a running graph resumes the task
the sim runs (its latched sim/task, nodes/sim_status.py). Its status names the members whose policy node
is not active (learnt from the lifecycle: nodes/member_states.py), and warns when the selected one is among
them: the sim's watchdog covers that gap until the member is activated again.

Every descriptor is handled, however fast they come (the latched depth-1 subscription hands over the
newest when the node falls behind), but at most ``EVENTS_PER_S`` selections and refusals a second are
logged and put on /diagnostics one by one; the rest are counted in the periodic status, so a client
flooding /pacman/task does not flood the log and /diagnostics in turn.
"""

from __future__ import annotations

import time
from pathlib import Path

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from pacman_msgs.msg import CommitteeSelection, TaskDescriptor
from pacman_msgs.srv import SelectTask
from pacman_ros.committee.manifest import ManifestError, load_manifest
from pacman_ros.nodes import names
from pacman_ros.nodes.committee_loader import declare_committee
from pacman_ros.nodes.diagnostics import ERROR, OK, WARN, Diagnostics, EventBudget
from pacman_ros.nodes.graph_parts import COMMITTEE_SIZE_KEY, ROLE_KEY, SELECTOR
from pacman_ros.nodes.grow_manager import GrowManager
from pacman_ros.nodes.member_states import MemberStates
from pacman_ros.nodes.parameters import declare
from pacman_ros.nodes.policy_status import ACTIVE
from pacman_ros.nodes.qos import (
    SELECT_TASK_SERVICE,
    SELECTION_TOPIC,
    SIM_TASK_TOPIC,
    TASK_TOPIC,
    TOPIC_QOS,
    create_graph_publisher,
)
from pacman_ros.nodes.runner import ConfigurationError, run_node, spin_until_shutdown
from pacman_ros.nodes.sim_status import NO_MEMBER, FollowedTask, following_task
from pacman_ros.nodes.sim_time import Stamper, steady_timer
from pacman_ros.nodes.wire import to_wire
from pacman_ros.tasks.family import DescriptorError, Task

STATUS_PERIOD_S = 1.0
EVENTS_PER_S = 20  # selections and refusals logged one by one per second; past that, counted in the status
START_POLL_S = 0.25
START_MAX_WAIT_S = 5.0  # with no sim reporting by then, select the start-up task anyway


class SelectorNode(Node):
    """Subscribes /pacman/task, serves pacman/select_task, publishes /pacman/selection (latched) and /diagnostics."""

    def __init__(self) -> None:
        super().__init__(names.SELECTOR)
        directory, self.manifest, self.family = declare_committee(self)
        initial = declare(
            self,
            "task_id",
            "",
            "Task selected at start-up before any /pacman/task descriptor "
            "(a task id of the committee's family); empty: wait for a descriptor. A selector that "
            "restarts in a running graph resumes the sim's current task instead.",
            read_only=True,
        )
        self.committee_dir = str(Path(directory).resolve()) if directory else ""
        try:
            self.initial_task = self.family.resolve(task_id=initial) if initial else None
        except DescriptorError as err:
            raise ConfigurationError(f"parameter 'task_id': {err}") from None
        self.sim_task: FollowedTask | None = None  # the task the sim follows, from sim/task; None: not heard yet
        self.member_states = MemberStates(self, self.manifest.k)
        self.sequence = 0
        self.current: CommitteeSelection | None = None
        self.current_task: Task | None = None
        self.refused = 0
        self.last_refusal = ""
        self.diagnostics = Diagnostics(self)
        self.budget = EventBudget(EVENTS_PER_S)
        self.stamper = Stamper(self)
        self.publisher = create_graph_publisher(self, CommitteeSelection, SELECTION_TOPIC)
        self.create_subscription(TaskDescriptor, TASK_TOPIC, self.on_descriptor, TOPIC_QOS[TASK_TOPIC])
        self.create_service(SelectTask, SELECT_TASK_SERVICE, self.on_select_task)
        steady_timer(self, STATUS_PERIOD_S, self.report_status)
        # The selection is latched by this process alone: after a restart it must be published again, and
        # it must be the task the graph is running, not the start-up one. The sim's latched sim/task tells which.
        self.sim_task_sub = self.create_subscription(
            CommitteeSelection, SIM_TASK_TOPIC, self.on_sim_task, TOPIC_QOS[SIM_TASK_TOPIC]
        )
        self.grow = GrowManager(self, self.committee_dir, lambda: self.manifest, self.member_states, self.reload)
        self.start_deadline = time.monotonic() + START_MAX_WAIT_S
        self.start_timer = steady_timer(self, START_POLL_S, self.start)
        self.get_logger().info(
            f"committee {self.committee_dir}: family {self.manifest.family}, K={self.manifest.k}, "
            f"epsilon={self.manifest.epsilon:g} ({self.manifest.norm})"
        )

    def on_sim_task(self, msg: CommitteeSelection) -> None:
        """At start-up: the task of the selection the sim follows (member NO_MEMBER: none yet)."""
        self.sim_task = following_task(self.family, msg)

    def start(self) -> None:
        """Polled until decided: resume the task the sim follows (this selector restarted in a live graph), or
        select the start-up task (the sim follows no selection yet, or no sim answered in time)."""
        waited_out = time.monotonic() >= self.start_deadline
        if self.current is None and self.sim_task is None and not waited_out:
            return
        self.start_timer.cancel()
        self.destroy_subscription(self.sim_task_sub)  # only a start-up matters: later, this node is the source
        if self.current is not None:  # a descriptor came first
            return
        if self.sim_task is not None and self.sim_task.task_id:
            try:
                task = self.family.resolve(task_id=self.sim_task.task_id, params=self.sim_task.params)
            except DescriptorError as err:
                self.get_logger().error(f"cannot resume the sim's task {self.sim_task.task_id!r}: {err}")
                return
            self.get_logger().info(f"resuming the task the sim is running, {task.task_id} (this selector restarted)")
            self.select(task)
        elif self.initial_task is not None:
            self.select(self.initial_task)

    def on_descriptor(self, descriptor: TaskDescriptor) -> None:
        """A descriptor on /pacman/task: nobody waits for the answer but the log and /diagnostics."""
        self.take(descriptor)

    def on_select_task(self, request: SelectTask.Request, response: SelectTask.Response) -> SelectTask.Response:
        """pacman/select_task: the same as /pacman/task, answered with the selection or the reason for a refusal."""
        reason = self.take(request.descriptor)
        response.accepted, response.reason = not reason, reason
        if self.current is not None:
            response.selection = self.current
        else:
            response.selection.member = NO_MEMBER
        return response

    def take(self, descriptor: TaskDescriptor) -> str:
        """Resolve and select (""), or refuse with the reason (returned); a refusal leaves the current selection."""
        try:
            if descriptor.family and descriptor.family != self.manifest.family:
                raise DescriptorError(
                    f"descriptor is for family {descriptor.family!r}, but this committee serves "
                    f"{self.manifest.family!r}"
                )
            task = self.family.resolve(
                task_id=descriptor.task_id,
                params=list(descriptor.parameters) or None,
                description=descriptor.description,
            )
            self.select(task)
        except ValueError as err:  # DescriptorError, or the cover refusing a parameter vector
            self.refuse(descriptor, str(err))
            return str(err)
        return ""

    def select(self, task: Task) -> None:
        """Publish the member whose representative is nearest to the task's parameters."""
        choice = self.manifest.select(task.params)
        member = self.manifest.members[choice.member]
        self.sequence += 1
        selection = CommitteeSelection(
            task_id=task.task_id,
            member=choice.member,
            member_name=member.name,
            distance=float(choice.distance),
            covered=bool(choice.covered),
            sequence=self.sequence,
        )
        selection.parameters = to_wire(task.params)
        self.stamper.stamp(selection.header.stamp)
        self.publisher.publish(selection)
        self.current, self.current_task = selection, task
        if not choice.covered and self.grow.enabled:
            self.grow.on_uncovered(task.task_id, task.params, choice.member, float(choice.distance))
        if not self.budget.allow():
            return
        summary = (
            f"selection {self.sequence}: task {task.task_id} -> member {choice.member} ({member.name}), "
            f"distance {choice.distance:.4g}"
        )
        if choice.covered:
            self.get_logger().info(summary)
        else:
            self.get_logger().warning(
                f"{summary}: outside every epsilon-ball (epsilon {self.manifest.epsilon:g}); "
                "the nearest member serves it"
            )
            self.diagnostics.publish(
                WARN,
                f"task {task.task_id} not covered: nearest member {choice.member} used",
                {
                    "task_id": task.task_id,
                    "member": choice.member,
                    "distance": choice.distance,
                    "epsilon": self.manifest.epsilon,
                },
                part="selection",
            )

    def reload(self) -> None:
        """The committee's manifest again (a member grown or undone: nodes/grow_manager.py); the current task goes
        to the member now nearest it, if that changed. A manifest that does not load keeps the one in use."""
        try:
            manifest = load_manifest(self.committee_dir)
        except ManifestError as err:
            self.get_logger().error(f"committee reload refused, K={self.manifest.k} stays: {err}")
            return
        before, self.manifest = self.manifest.k, manifest
        for member in range(manifest.k):
            self.member_states.track(member)
        self.get_logger().info(f"committee {self.committee_dir} reloaded: K={before} -> K={manifest.k}")
        task, current = self.current_task, self.current
        if task is not None and current is not None and manifest.select(task.params).member != current.member:
            self.select(task)

    def refuse(self, descriptor: TaskDescriptor, reason: str) -> None:
        self.refused += 1
        self.last_refusal = reason
        if not self.budget.allow():
            return
        kept = f"member {self.current.member} stays selected" if self.current else "no task is selected yet"
        self.get_logger().error(f"refused task descriptor: {reason} ({kept})")
        self.diagnostics.publish(
            ERROR,
            f"refused task descriptor: {reason}",
            {
                "task_id": descriptor.task_id,
                "parameters": list(descriptor.parameters),
                "description": descriptor.description,
                "kept": kept,
            },
            part="descriptor",
        )

    def report_status(self) -> None:
        self.member_states.refresh()
        states = self.member_states.states
        current = self.current
        flood = self.budget.take_unreported()
        if flood:
            self.get_logger().warning(
                f"{flood} selections and refusals in the last second were past the "
                f"{EVENTS_PER_S}/s logged one by one (a flood of descriptors?); "
                f"counted here: sequence {self.sequence}, refused {self.refused}"
            )
        values: dict[str, object] = {
            ROLE_KEY: SELECTOR,
            "committee": self.committee_dir,
            "family": self.manifest.family,
            COMMITTEE_SIZE_KEY: self.manifest.k,
            "epsilon": self.manifest.epsilon,
            "norm": self.manifest.norm,
            "sequence": self.sequence,
            "refused": self.refused,
            "last_refusal": self.last_refusal,
            "unreported_events": self.budget.unreported_total,
            "inactive_members": ",".join(str(m) for m, state in sorted(states.items()) if state != ACTIVE),
            **self.grow.status(),
        }
        if current is None:
            self.diagnostics.publish(OK, "waiting for a task on /pacman/task", values)
            return
        values.update(
            task_id=current.task_id,
            member=current.member,
            member_name=current.member_name,
            distance=current.distance,
            covered=current.covered,
        )
        state = states.get(current.member, ACTIVE)
        level = OK if current.covered and state == ACTIVE else WARN
        self.diagnostics.publish(
            level,
            f"task {current.task_id} -> member {current.member}"
            + ("" if current.covered else " (not covered)")
            + ("" if state == ACTIVE else f" (member {current.member} is {state}: the sim's watchdog covers)"),
            values,
        )

    def run(self) -> bool:
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        try:
            spin_until_shutdown(executor)
        finally:
            executor.shutdown()
        return True

    def close(self) -> None:
        self.grow.close()


def main(argv: list[str] | None = None) -> int:
    return run_node(
        SelectorNode,
        argv,
        "pacman-selector",
        "Committee selector: maps /pacman/task descriptors to a member on /pacman/selection.",
    )


if __name__ == "__main__":
    raise SystemExit(main())
