"""A lean control path next to a normal rclpy executor.

Measured here (docs/graph.md): one ``SingleThreadedExecutor.spin_once`` costs about 140 us of Python
per message, because it rebuilds a wait set over every entity of the node (seven parameter and type
services, timers, subscriptions) each time. A lock-step control loop pays that on both sides of every
step: a bare round trip between two processes on SingleThreadedExecutors already takes 0.55-0.7 ms
here, before any simulation or inference. The control path therefore bypasses the executor:

- the control subscriptions (observations or actions, and the selection, which must switch the acting
  member within one step; made with ``HotLoop.subscribe``) go in a ``HotPathGroup``, a callback group
  the executor never waits on;
- the node's main thread waits on those alone (plus a wake-up guard condition and the SIGINT guard)
  with one reused rcl wait set, the way ``rclpy.wait_for_message`` does;
- a subscription may join the control path later, from any thread (the robot bridge's inputs, made at
  configure) and leave it (``unsubscribe``): the main thread destroys it between two waits, never while
  its wait set holds it;
- everything else (parameter services, slow topics, timers) runs on a ``SingleThreadedExecutor`` in
  a background thread, and hands work to the main thread with ``HotLoop.wake()``; the main thread
  applies it between two control steps.

The wait set is rclpy's own binding (``rclpy.impl.implementation_singleton``), the one
``rclpy.wait_for_message`` uses; rclpy has no public wait-set class.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import Any

from rclpy.callback_groups import CallbackGroup
from rclpy.executors import ExternalShutdownException, ShutdownException, SingleThreadedExecutor
from rclpy.guard_condition import GuardCondition
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerGuardCondition
from rclpy.subscription import Subscription

from pacman_ros.nodes.qos import TOPIC_QOS


class HotPathGroup(CallbackGroup):
    """A callback group the executor never waits on or runs: a HotLoop takes its entities' messages."""

    def can_execute(self, entity: Any) -> bool:
        return False

    def beginning_execution(self, entity: Any) -> bool:
        return False

    def ending_execution(self, entity: Any) -> None:
        return None


class HotLoop:
    """Main-thread waits on the control subscriptions; a background executor thread for the rest of the node."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.group = HotPathGroup()
        self._subscriptions: list[Subscription] = []
        self._retired: list[Subscription] = []  # left the control path; destroyed by the main thread's next wait
        self._lock = threading.Lock()  # the subscription lists, between the main thread and the others
        self._wake = GuardCondition(None, None, context=node.context)
        self._sigint = SignalHandlerGuardCondition(context=node.context)
        self._executor = SingleThreadedExecutor(context=node.context)
        self._executor.add_node(node)
        self._thread = threading.Thread(target=self._spin_background, name=f"{node.get_name()}-executor")
        self._wait_set: Any = None
        self.background_error: BaseException | None = None

    def add_node(self, node: Node) -> None:
        """Serve another node of this process's on the background executor (several members in one process);
        the control subscriptions stay ``node``'s given at construction."""
        self._executor.add_node(node)

    def subscribe(self, msg_type: Any, topic: str, qos: QoSProfile | None = None, raw: bool = False) -> Subscription:
        """Put a topic on the control path (with the topic's QoS from qos.py unless ``qos`` is given); the main
        thread takes its messages in ``wait``, in the order the subscriptions were made (``raw``: as the bytes
        DDS delivered, for a reader that decodes only what it needs, nodes/cdr.py). From another thread while
        the main thread waits, the subscription counts from its next wait on."""
        subscription = self.node.create_subscription(
            msg_type, topic, lambda _: None, qos or TOPIC_QOS[topic], callback_group=self.group, raw=raw
        )
        with self._lock:
            self._subscriptions.append(subscription)
            self._wait_set = None
        self.wake()
        return subscription

    def unsubscribe(self, subscriptions: Sequence[Subscription]) -> None:
        """Take subscriptions off the control path (thread-safe): no ``wait`` returns their messages once this
        returns (one in progress drops them), and the next one destroys them, outside any wait."""
        with self._lock:
            self._subscriptions = [s for s in self._subscriptions if s not in subscriptions]
            self._retired.extend(subscriptions)
            self._wait_set = None
        self.wake()

    def start(self) -> None:
        """Start serving the node's other callbacks in the background thread."""
        self._thread.start()

    def _spin_background(self) -> None:
        try:
            self._executor.spin()
        except (ExternalShutdownException, ShutdownException):
            pass
        except BaseException as err:  # a failed callback: make ok() false so the node exits and is restarted
            if not self.node.context.ok():
                # SIGINT/SIGTERM shut the context down while the executor was between two waits: rclpy then
                # raises RCLError ("the given context is not valid") instead of ExternalShutdownException.
                return
            self.background_error = err
            self.node.get_logger().error(f"background callback failed: {type(err).__name__}: {err}")
            self.wake()

    def ok(self) -> bool:
        """False once the context is shut down (SIGINT, SIGTERM) or a background callback failed."""
        return self.node.context.ok() and self.background_error is None

    def wake(self) -> None:
        """Make the main thread's current wait return (thread-safe): work is waiting for it."""
        self._wake.trigger()

    def wait(
        self, timeout_s: float, only: Sequence[Subscription] | None = None
    ) -> tuple[list[tuple[Subscription, Any]], bool]:
        """Wait up to ``timeout_s`` for messages on the hot subscriptions (or ``only`` those: the others' messages
        stay queued in DDS, at no cost to this process); returns every message taken, subscription by subscription
        in the order they were added, and whether ``wake()`` was called."""
        with self._lock:
            retired, self._retired = self._retired, []
            if self._wait_set is None:
                self._wait_set = _rclpy.WaitSet(len(self._subscriptions), 2, 0, 0, 0, 0, self.node.context.handle)
            listened = self._subscriptions if only is None else only
            ws = self._wait_set
        for sub in retired:
            self.node.destroy_subscription(sub)
        ws.clear_entities()
        for sub in listened:
            ws.add_subscription(sub.handle)
        ws.add_guard_condition(self._wake.handle)
        ws.add_guard_condition(self._sigint.handle)
        ws.wait(max(0, int(timeout_s * 1e9)))
        woken = self._wake.handle.pointer in ws.get_ready_entities("guard_condition")
        ready = ws.get_ready_entities("subscription")
        taken: list[tuple[Subscription, Any]] = []
        if ready:
            with self._lock:  # unsubscribed during this wait: none of its messages (it goes at the next wait)
                gone = set(self._retired)
            for sub in listened:
                if sub not in gone and sub.handle.pointer in ready:
                    while (item := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                        taken.append((sub, item[0]))
        return taken, woken

    def close(self) -> None:
        """Stop the background thread and release the guard conditions (call before destroying the node)."""
        self._executor.shutdown(timeout_sec=2.0)
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)
        self._wait_set = None
        self._sigint.destroy()
        self._wake.destroy()
