"""pacman-task-stream: the graph's selector with a joystick or a planner as its task source.

It is ``pacman-selector`` (same node name, ``pacman_selector``; the same /pacman/task descriptors, pacman/select_task
service, resumption from sim/task and status) that also takes a stream of geometry_msgs/Twist (``cmd_vel``),
TwistStamped or sensor_msgs/Joy as task parameters, by the field mapping of ``task_source.*``
(``pacman_ros.robot.task_stream.parse_task_source``). Run it instead of pacman-selector, so one node owns
/pacman/selection: every message becomes a selection (latched, the sequence growing by one), whose parameters are
that message's, so the task the policy sees follows every message. The member does not follow every message: it is
``StickySelector``'s (``hysteresis`` beyond the committee's epsilon, ``dwell_s`` before a switch), so a 50 Hz stream
that wavers about a ball's boundary does not switch members at each message. A descriptor on /pacman/task (or the
service) chooses its nearest member at once, as the plain selector does; the stream goes on from that member.

Only a switch of member is logged and put on /diagnostics; a message that keeps the member is not an event.

    pacman-task-stream --ros-args --params-file params.yaml   # task_source.params: [linear.x], hysteresis, dwell_s
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from geometry_msgs.msg import Twist, TwistStamped
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Joy

from pacman_msgs.msg import TaskDescriptor
from pacman_ros.committee.cover import Selection, pairwise_distance
from pacman_ros.committee.manifest import Manifest
from pacman_ros.nodes.diagnostics import EventBudget
from pacman_ros.nodes.parameters import declare
from pacman_ros.nodes.runner import ConfigurationError, run_node
from pacman_ros.nodes.section_parameters import parameter_tree
from pacman_ros.nodes.selector import EVENTS_PER_S, SelectorNode
from pacman_ros.robot.layout import TWIST, LayoutError, SampleError
from pacman_ros.robot.task_stream import JOY, TASK_SOURCE_KEYS, TWIST_STAMPED, StickySelector, parse_task_source
from pacman_ros.tasks.family import DescriptorError

SOURCE_CLASSES: dict[str, Any] = {TWIST: Twist, TWIST_STAMPED: TwistStamped, JOY: Joy}
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.BEST_EFFORT)
"""Best effort matches a reliable and a best-effort publisher alike; 50 messages of slack (1 s at 50 Hz)."""


@dataclass
class StickyManifest(Manifest):
    """The committee's manifest whose ``select`` (what the selector calls for each task) keeps the member through
    a stream's noise: the cover's distances, the choice ``chooser``'s, at this process's steady clock."""

    chooser: StickySelector | None = None

    @classmethod
    def of(cls, manifest: Manifest, chooser: StickySelector) -> StickyManifest:
        return cls(**{f.name: getattr(manifest, f.name) for f in fields(manifest)}, chooser=chooser)

    def select(self, theta: np.ndarray) -> Selection:
        if self.chooser is None:
            return super().select(theta)
        vec = np.asarray(theta, dtype=np.float64)
        distances = pairwise_distance(vec[None, :], self.representatives, self.norm)[0]  # type: ignore[arg-type]
        member = self.chooser.choose(distances, time.monotonic())
        return Selection(
            member=member, distance=float(distances[member]), covered=bool(distances[member] <= self.epsilon)
        )


class SwitchBudget(EventBudget):
    """The selector's event budget, with the stream's messages that keep the member left out: not events."""

    def __init__(self, per_s: int, node: TaskStreamNode) -> None:
        super().__init__(per_s)
        self.node = node

    def allow(self) -> bool:
        return not self.node.kept_member() and super().allow()


class TaskStreamNode(SelectorNode):
    """pacman-selector with ``task_source`` messages as tasks, and a member that holds through their noise."""

    def __init__(self) -> None:
        super().__init__()
        spec = parameter_tree(self, "task_source", TASK_SOURCE_KEYS, "The task source")
        hysteresis = declare(
            self,
            "hysteresis",
            0.0,
            "The member keeps a streamed task while it lies within the committee's epsilon plus this margin of the "
            "member's representative (the manifest's norm).",
            read_only=True,
            float_range=(0.0, 1e9),
        )
        dwell_s = declare(
            self,
            "dwell_s",
            0.0,
            "Seconds a streamed task must keep choosing another member before the switch.",
            read_only=True,
            float_range=(0.0, 3600.0),
        )
        try:
            self.source = parse_task_source(spec, self.family.param_dim)
            self.chooser = StickySelector(self.manifest.epsilon, hysteresis, dwell_s)
        except LayoutError as err:
            raise ConfigurationError(str(err)) from None
        self.manifest = StickyManifest.of(self.manifest, self.chooser)
        self.budget = SwitchBudget(EVENTS_PER_S, self)
        self.streaming = False  # a stream message is being selected
        self.member_before: int | None = None  # the member before it
        self.create_subscription(SOURCE_CLASSES[self.source.kind], self.source.topic, self.on_stream, STREAM_QOS)
        self.get_logger().info(
            f"task source: {self.source.kind} on {self.resolve_topic_name(self.source.topic)} "
            f"({', '.join(self.source.fields) or ', '.join(f'axis {i}' for i in self.source.axes)}); hysteresis "
            f"{hysteresis:g}, dwell {dwell_s:g} s"
        )

    def kept_member(self) -> bool:
        """Whether the selection just made is a stream message's that kept the member."""
        current = self.current
        return self.streaming and current is not None and current.member == self.member_before

    def on_stream(self, msg: Any) -> None:
        """One message of the task source: its task selected, the member held or switched by the chooser."""
        try:
            params = self.source.params(msg)
            task = self.family.resolve(params=params)
        except (SampleError, DescriptorError) as err:
            self.refuse(TaskDescriptor(), f"{self.resolve_topic_name(self.source.topic)}: {err}")
            return
        self.member_before = self.current.member if self.current is not None else None
        self.streaming = True
        try:
            self.select(task)
        finally:
            self.streaming = False

    def take(self, descriptor: TaskDescriptor) -> str:
        """A descriptor (/pacman/task, pacman/select_task): its nearest member at once, as pacman-selector does."""
        self.chooser.reset()
        return super().take(descriptor)


def main(argv: list[str] | None = None) -> int:
    return run_node(
        TaskStreamNode,
        argv,
        "pacman-task-stream",
        "Committee selector with a Twist or Joy stream as the task source (hysteresis and a dwell on the member).",
    )


if __name__ == "__main__":
    raise SystemExit(main())
