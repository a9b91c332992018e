"""Status and faults of a node on /diagnostics (diagnostic_msgs/DiagnosticArray), the ROS way: for monitoring.

Every node reports once a second (what ``pacman-ctl status`` shows) and at once when something goes
wrong (a refused descriptor, a watchdog that fired), so rqt_robot_monitor, a diagnostic aggregator or
``pacman-ctl echo /diagnostics`` see faults as they happen. The topic is the absolute /diagnostics in
every namespace, so one aggregator sees every robot; a node under a namespace names it in its status
(``robot1/pacman_sim: watchdog``). No node reads /diagnostics to decide anything: what nodes learn from
each other travels on topics and services of its own (the sim's latched sim/task, the lifecycle's
transition_event and get_state, the selector's select_task).
"""

from __future__ import annotations

import time
from collections.abc import Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from pacman_ros.nodes.qos import DIAGNOSTICS_TOPIC, create_graph_publisher

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR


def status_name(namespace: str, node: str, part: str = "") -> str:
    """The name a node's status carries: ``pacman_sim``, ``pacman_sim: watchdog``, under a namespace
    ``robot1/pacman_sim`` (the aggregator's path separator, so each robot is one branch)."""
    prefix = namespace.strip("/")
    return (f"{prefix}/" if prefix else "") + node + (f": {part}" if part else "")


class Diagnostics:
    """Publishes DiagnosticStatus entries named after the node (``[<ns>/]<node>`` or ``[<ns>/]<node>: <part>``)."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self._publisher = create_graph_publisher(node, DiagnosticArray, DIAGNOSTICS_TOPIC)

    def status(
        self, level: bytes, message: str, values: Mapping[str, object] | None = None, part: str = ""
    ) -> DiagnosticStatus:
        """One status of this node: level (OK/WARN/ERROR), a one-line message and key/value details."""
        return DiagnosticStatus(
            level=level,
            name=status_name(self._node.get_namespace(), self._node.get_name(), part),
            message=message,
            hardware_id=self._node.get_fully_qualified_name(),
            values=[KeyValue(key=k, value=str(v)) for k, v in (values or {}).items()],
        )

    def send(self, statuses: list[DiagnosticStatus]) -> None:
        """Statuses in one DiagnosticArray (several nodes of one process report in one message)."""
        array = DiagnosticArray(status=statuses)
        array.header.stamp = self._node.get_clock().now().to_msg()
        self._publisher.publish(array)

    def publish(self, level: bytes, message: str, values: Mapping[str, object] | None = None, part: str = "") -> None:
        """One status, sent at once."""
        self.send([self.status(level, message, values, part)])


class EventBudget:
    """At most ``per_s`` one-by-one reports (log line and /diagnostics) per second; the rest are counted.

    A client that floods a node (say 1,000 descriptors a second) must not flood the log and /diagnostics in
    turn: every event is still handled and counted, but past the budget it is reported in the node's
    periodic status (``take_unreported``) instead of one by one.
    """

    def __init__(self, per_s: int) -> None:
        self.per_s = per_s
        self._window_start = time.monotonic()
        self._used = 0
        self._unreported = 0
        self.unreported_total = 0  # every event past the budget since the start

    def allow(self) -> bool:
        """Whether this event may be reported one by one (thread-safe enough: one executor thread calls it)."""
        now = time.monotonic()
        if now - self._window_start >= 1.0:
            self._window_start, self._used = now, 0
        if self._used < self.per_s:
            self._used += 1
            return True
        self._unreported += 1
        self.unreported_total += 1
        return False

    def take_unreported(self) -> int:
        """How many events were past the budget since the last call."""
        count, self._unreported = self._unreported, 0
        return count
