"""nodes/hot_path.py: a subscription joins the control path from another thread while the main thread waits, and
leaves it the same way, destroyed by the main thread between two waits (the robot bridge's inputs at configure
and cleanup). Real rclpy, two nodes in two contexts of this process, over DDS."""

from __future__ import annotations

import os
import threading

import rclpy
from rclpy.context import Context
from rclpy.node import Node
from std_msgs.msg import String

from harness.graph import wait_until
from pacman_ros.nodes.hot_path import HotLoop
from pacman_ros.nodes.qos import EVENTS


def test_a_subscription_joins_and_leaves_the_control_path_from_another_thread() -> None:
    contexts = [Context(), Context()]
    for context in contexts:
        rclpy.init(context=context)
    node = Node(f"pacman_hot_{os.getpid()}", context=contexts[0])
    talker = Node(f"pacman_hot_talker_{os.getpid()}", context=contexts[1])
    hot = HotLoop(node)
    hot.start()
    publisher = talker.create_publisher(String, "hot_topic", EVENTS)
    taken: list[str] = []
    woken: list[bool] = []
    stop = threading.Event()

    def main_thread() -> None:  # the node's main thread, as a node's run() is
        while not stop.is_set():
            got, wake = hot.wait(0.2)
            taken.extend(msg.data for _, msg in got)
            woken.append(wake)

    loop = threading.Thread(target=main_thread)
    loop.start()
    try:
        subscription = hot.subscribe(String, "hot_topic", EVENTS)  # from this thread, while the loop waits
        wait_until(lambda: publisher.get_subscription_count() == 1, 20, "the late subscription matched")
        publisher.publish(String(data="one"))
        wait_until(lambda: "one" in taken, 20, "the message on the control path")
        hot.unsubscribe([subscription])
        wait_until(lambda: subscription not in list(node.subscriptions), 20, "destroyed by the main thread")
        wait_until(lambda: publisher.get_subscription_count() == 0, 20, "the reader gone from DDS")
        publisher.publish(String(data="two"))
        waits = len(woken)
        wait_until(lambda: len(woken) > waits + 2, 20, "the loop waiting on")  # "two" had time to come back
        assert "two" not in taken and any(woken), (taken, woken)
    finally:
        stop.set()
        loop.join(timeout=10)
        hot.close()
        node.destroy_node()
        talker.destroy_node()
        for context in contexts:
            rclpy.try_shutdown(context=context)
