"""pacman-launch's lifecycle manager: brings every managed node to active after each (re)start.

One rclpy node in a context of its own, spun in a background thread; one short thread per node start
that reads the node's state and makes the transitions left to active (configure, activate; none for a
node that autostarted). A node that fails to configure is reported and shut down: it then
exits with code 2, and the launcher treats it as any configuration error (no restart, the graph stops).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from pacman_ros.nodes.ros_defaults import apply_ros_defaults
from pacman_ros.tools.lifecycle_client import LifecycleClient, LifecycleError

if TYPE_CHECKING:
    from pacman_ros.tools.launch import NodeProcess

DISCOVERY_TIMEOUT_S = 60.0  # a node's start-up (imports, committee, DDS discovery) on a loaded machine
CALL_TIMEOUT_S = 30.0  # configure loads and checks a checkpoint


class LifecycleManager:
    """Configures and activates managed children; ``say`` writes the launcher's lines."""

    def __init__(self, say: Callable[[str, str], None], namespace: str = "") -> None:
        """``namespace``: the graph's (pacman-launch --namespace); the managed nodes' names resolve in it."""
        self.say = say
        apply_ros_defaults()  # the launcher's own participant stays on loopback, as its children do
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node(f"pacman_launch_{os.getpid()}", namespace=namespace, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.spinner = threading.Thread(target=self._spin, name="lifecycle-manager", daemon=True)
        self.spinner.start()
        self.active: set[str] = set()
        self.managed: set[str] = set()
        self.lock = threading.Lock()

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except ExternalShutdownException:
            pass

    def bring_up(self, child: NodeProcess) -> None:
        """Configure and activate this start of ``child``'s managed nodes, each in a thread of its own."""
        names = child.spec.managed_nodes()
        with self.lock:
            self.managed.update(names)
            self.active.difference_update(names)
        for name in names:
            threading.Thread(target=self._bring_up, args=(child, child.process, name), daemon=True).start()

    def _bring_up(self, child: NodeProcess, process: object, name: str) -> None:
        client = LifecycleClient(self.node, name)
        try:
            if not client.ready(DISCOVERY_TIMEOUT_S):
                if child.process is process and child.running():
                    self.say("launch", f"{name}: no lifecycle services within {DISCOVERY_TIMEOUT_S:g} s")
                return
            state = client.state(CALL_TIMEOUT_S)
            if state == "unconfigured":
                if not client.transition("configure", CALL_TIMEOUT_S):
                    self.say("launch", f"{name} failed to configure (its reason is in its log above): shutting it down")
                    client.transition("shutdown", CALL_TIMEOUT_S)
                    return
                state = "inactive"
            if state == "inactive" and not client.transition("activate", CALL_TIMEOUT_S):
                self.say("launch", f"{name} configured but failed to activate")
                return
            if state not in ("unconfigured", "inactive", "active"):
                self.say("launch", f"{name} is {state}: expected it unconfigured, inactive or active")
                return
        except LifecycleError as err:
            if child.process is process and child.running():
                self.say("launch", f"{name}: {err}")
            return
        finally:
            self.node.destroy_client(client.get)
            self.node.destroy_client(client.change)
        with self.lock:
            self.active.add(name)
            everyone = self.active == self.managed
        self.say("launch", f"{name} active" + (f"; all {len(self.managed)} managed nodes active" if everyone else ""))

    def close(self) -> None:
        """Stop the spinner before the node goes: a thread left inside rcl at exit aborts the process."""
        self.executor.shutdown(timeout_sec=2.0)
        rclpy.try_shutdown(context=self.context)
        self.spinner.join(timeout=5.0)
        self.node.destroy_node()
