"""Topic and service names and QoS profiles of the deployment graph, in one place so every node and tool agrees.

Two kinds of topics:
- state that a late joiner must get (the current task, the current selection, the task the sim runs):
  reliable and transient local with depth 1, so a node that starts, or restarts, later still learns it;
- the control stream (observations and actions): reliable with a small depth. Lock-step has one
  message in flight at a time; in real time a deep queue would only deliver stale commands.

Every node publishes through ``create_graph_publisher``, which accepts QoS overrides from parameters
(``qos_overrides.<topic>.publisher.<policy>``, rclpy's QoSOverridingOptions): a deployment can change a
publisher's reliability, durability, history or depth in its params file without code (docs/graph.md).
"""

from __future__ import annotations

import copy
from typing import Any

from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions

# Relative names: a graph launched in a namespace (pacman-launch --namespace robot1) lives under
# /robot1/pacman/task and so on; in the root namespace they are /pacman/task, /sim/observation, ...
TASK_TOPIC = "pacman/task"
SELECTION_TOPIC = "pacman/selection"
OBSERVATION_TOPIC = "sim/observation"
ACTION_TOPIC = "pacman/action"
JOINT_STATES_TOPIC = "joint_states"  # the ROS name (joint_state_broadcaster's): /robot1/joint_states in a namespace
EPISODE_TOPIC = "pacman/episode"
SIM_TASK_TOPIC = "sim/task"  # the selection the sim follows, latched: a restarted selector resumes from it
GROW_TOPIC = "pacman/grow"  # pacman_msgs/GrowRequest: the selector's grow requests, each state as it changes
# Absolute by ROS convention: one aggregator sees every robot (status names carry the namespace), and
# rclpy's TimeSource listens on /clock.
DIAGNOSTICS_TOPIC = "/diagnostics"
CLOCK_TOPIC = "/clock"
SELECT_TASK_SERVICE = "pacman/select_task"  # pacman_msgs/srv/SelectTask, served by the selector
GROW_SERVICE = "~/grow"  # pacman_msgs/srv/Grow, the selector's: accept, retry, undo (pacman-ctl grow)

LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""Current task and current selection: the last value reaches every subscriber, late ones included."""

CONTROL = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=20,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""Observations and actions: reliable, small depth. The nodes only ever act on the newest message; the
depth is the slack a monitoring reader (pacman-ctl echo, a recorder) has before a reliable writer
drops samples it has not acknowledged: 20 ms at 1,000 steps/s."""

NEWEST = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=CONTROL.depth,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
"""A reader of the control stream that acts on the newest message only (the sim's actions, the policies'
observations): best effort, so one lost packet does not hold back the ones after it. A reliable reader
gets its samples in order, and a loss stops delivery until the repair: measured over two hosts at 5 %
loss, the real-time sim then filled 29 % of its ticks with the safe action, and lock-step ran at 26
steps/s (docs/deploy.md). What is lost is asked for again: the sim sends an unanswered observation
again after ``resend_after`` (sim/resend.py), and the policy answers it again. A best-effort reader
matches the reliable writers, so writers and every other reader stay as they are."""

EVENTS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""Episode results, joint states and diagnostics: the ROS defaults (reliable, depth 10)."""

REQUESTS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=20,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""Grow requests: a late joiner (pacman-ctl grow) gets the last 20 states, so every recent request's newest."""

CLOCK = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
"""/clock: only the newest time matters (rclpy's TimeSource subscribes best effort, depth 1; rclcpp's ClockQoS)."""

TOPIC_QOS: dict[str, QoSProfile] = {
    TASK_TOPIC: LATCHED,
    SELECTION_TOPIC: LATCHED,
    OBSERVATION_TOPIC: CONTROL,
    ACTION_TOPIC: CONTROL,
    JOINT_STATES_TOPIC: EVENTS,
    EPISODE_TOPIC: EVENTS,
    SIM_TASK_TOPIC: LATCHED,
    GROW_TOPIC: REQUESTS,
    DIAGNOSTICS_TOPIC: EVENTS,
    CLOCK_TOPIC: CLOCK,
}
"""The profile each graph topic is published with; tools subscribe with the same one (a transient-local
subscriber would not match a volatile publisher)."""


def create_graph_publisher(node: Node, msg_type: Any, topic: str) -> Publisher:
    """A publisher of a graph topic with its profile from TOPIC_QOS, overridable by the node's parameters
    (``qos_overrides./<resolved topic>.publisher.{reliability,durability,history,depth}``, read-only)."""
    profile = copy.copy(TOPIC_QOS[topic])  # rclpy applies the overrides to the profile it is given, in place
    return node.create_publisher(
        msg_type, topic, profile, qos_overriding_options=QoSOverridingOptions.with_default_policies()
    )


def resolved_topic(topic: str, namespace: str = "") -> str:
    """A graph topic's absolute name in ``namespace`` (/robot1/pacman/task; /diagnostics and /clock as they are)."""
    if topic.startswith("/"):
        return topic
    return "/" + "/".join(part for part in (namespace.strip("/"), topic) if part)


def graph_topic(topic: str, namespace: str = "") -> str | None:
    """The graph's own name (TASK_TOPIC, ...) for a topic named absolutely (/pacman/selection, in a namespace
    /robot1/pacman/selection) or relatively (pacman/selection); None for a topic that is not the graph's."""
    return next((name for name in TOPIC_QOS if topic in (name, resolved_topic(name, namespace))), None)


def qos_for(topic: str, namespace: str = "") -> QoSProfile | None:
    """The profile of a graph topic however it is named (see graph_topic), or None."""
    name = graph_topic(topic, namespace)
    return TOPIC_QOS[name] if name is not None else None
