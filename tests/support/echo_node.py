"""A separate-process echo for every pacman_msgs message: what arrives on /pacman_test/<Type>/in
is published back unchanged on /pacman_test/<Type>/out. Exits on SIGTERM or SIGINT."""

from __future__ import annotations

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from pacman_msgs import msg
from pacman_ros.nodes.ros_defaults import apply_ros_defaults

MESSAGE_TYPES = ("TaskDescriptor", "CommitteeSelection", "Observation", "Action", "EpisodeResult")


class Echo(Node):
    def __init__(self) -> None:
        super().__init__("pacman_test_echo")
        self._keep = []
        for name in MESSAGE_TYPES:
            kind = getattr(msg, name)
            publisher = self.create_publisher(kind, f"/pacman_test/{name}/out", 10)
            self._keep.append(self.create_subscription(kind, f"/pacman_test/{name}/in", publisher.publish, 10))


def main() -> int:
    apply_ros_defaults()
    rclpy.init()
    node = Echo()
    print("ready", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # SIGTERM between two waits of the executor: rclpy raises RCLError ("the given context is not valid")
        # instead of ExternalShutdownException (seen under load as a teardown error of the round-trip test)
        if rclpy.ok():
            raise
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
