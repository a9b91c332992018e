"""Topic names and QoS profiles of the deployment graph, in one place so every node and tool agrees.

Two kinds of topics:
- state that a late joiner must get (the current task and the current selection): reliable and
  transient local with depth 1, so a node that starts, or restarts, later still learns it;
- the control stream (observations and actions): reliable with a small depth. Lock-step has one
  message in flight at a time; in real time a deep queue would only deliver stale commands.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Relative names: a graph launched in a namespace (pacman-launch --namespace robot1) lives under
# /robot1/pacman/task and so on; in the root namespace they are /pacman/task, /sim/observation, ...
TASK_TOPIC = "pacman/task"
SELECTION_TOPIC = "pacman/selection"
OBSERVATION_TOPIC = "sim/observation"
ACTION_TOPIC = "pacman/action"
JOINT_STATES_TOPIC = "sim/joint_states"
EPISODE_TOPIC = "pacman/episode"
DIAGNOSTICS_TOPIC = "diagnostics"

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

TOPIC_QOS: dict[str, QoSProfile] = {
    TASK_TOPIC: LATCHED,
    SELECTION_TOPIC: LATCHED,
    OBSERVATION_TOPIC: CONTROL,
    ACTION_TOPIC: CONTROL,
    JOINT_STATES_TOPIC: EVENTS,
    EPISODE_TOPIC: EVENTS,
    DIAGNOSTICS_TOPIC: EVENTS,
}
"""The profile each graph topic is published with; tools subscribe with the same one (a transient-local
subscriber would not match a volatile publisher)."""


def graph_topic(topic: str, namespace: str = "") -> str | None:
    """The graph's own name (TASK_TOPIC, ...) for a topic named absolutely (/pacman/selection, in a namespace
    /robot1/pacman/selection) or relatively (pacman/selection); None for a topic that is not the graph's."""
    prefix = "/" + namespace.strip("/") + "/" if namespace.strip("/") else "/"
    relative = topic[len(prefix) :] if topic.startswith(prefix) else topic
    return relative if relative in TOPIC_QOS else None


def qos_for(topic: str, namespace: str = "") -> QoSProfile | None:
    """The profile of a graph topic however it is named (see graph_topic), or None."""
    name = graph_topic(topic, namespace)
    return TOPIC_QOS[name] if name is not None else None
