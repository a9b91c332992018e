"""Status and faults of a node on /diagnostics (diagnostic_msgs/DiagnosticArray), the ROS way.

Every node reports once a second (what ``pacman-ctl status`` shows) and at once when something goes
wrong (a refused descriptor, a watchdog that fired), so rqt_robot_monitor, a diagnostic aggregator or
``pacman-ctl echo /diagnostics`` see faults as they happen.
"""

from __future__ import annotations

from collections.abc import Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from pacman_ros.nodes.qos import DIAGNOSTICS_TOPIC, TOPIC_QOS

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR


class Diagnostics:
    """Publishes DiagnosticStatus entries named after the node (``<node>`` or ``<node>: <part>``)."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self._publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, TOPIC_QOS[DIAGNOSTICS_TOPIC])

    def publish(self, level: bytes, message: str, values: Mapping[str, object] | None = None, part: str = "") -> None:
        """One status: level (OK/WARN/ERROR), a one-line message and key/value details."""
        name = self._node.get_name() + (f": {part}" if part else "")
        status = DiagnosticStatus(level=level, name=name, message=message, hardware_id=self._node.get_fully_qualified_name(),
                                  values=[KeyValue(key=k, value=str(v)) for k, v in (values or {}).items()])
        array = DiagnosticArray(status=[status])
        array.header.stamp = self._node.get_clock().now().to_msg()
        self._publisher.publish(array)
