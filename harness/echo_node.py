"""A separate-process echo for every pacman_msgs message: what arrives on /pacman_test/<Type>/in
is published back unchanged on /pacman_test/<Type>/out. Exits 0 on SIGTERM or SIGINT."""

from __future__ import annotations

import sys

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from pacman_msgs import msg
from pacman_ros.nodes.runner import run_node, spin_until_shutdown

MESSAGE_TYPES = ("TaskDescriptor", "CommitteeSelection", "Observation", "Action", "EpisodeResult")


class Echo(Node):
    def __init__(self) -> None:
        super().__init__("pacman_test_echo")
        self._keep = []
        for name in MESSAGE_TYPES:
            kind = getattr(msg, name)
            publisher = self.create_publisher(kind, f"/pacman_test/{name}/out", 10)
            self._keep.append(self.create_subscription(kind, f"/pacman_test/{name}/in", publisher.publish, 10))
        print("ready", flush=True)

    def run(self) -> bool:
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        spin_until_shutdown(executor)
        return True

    def close(self) -> None:
        return None


if __name__ == "__main__":
    sys.exit(run_node(Echo, None, "pacman-test-echo", __doc__ or ""))
