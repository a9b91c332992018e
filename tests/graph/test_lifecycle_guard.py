"""The rclpy bug nodes/lifecycle_guard.py works around is still in the wheel (ros2/rclpy issue 1209).

An unguarded rclpy LifecycleNode in a context of its own is asked over DDS, by a client node in another
context, for transition id 3 (activate) while unconfigured. rclpy 7.1.6 raises inside the change_state
callback and the node's executor ends; with ros2/rclpy PR 1319 in the wheel the call is answered
success=false instead, and this test fails to say the guard can go. (The guarded policy node answering
success=false and living on: tests/graph/test_graph_managed.py.)
"""

from __future__ import annotations

import os
import threading

import rclpy
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import LifecycleNode
from rclpy.node import Node

from harness.graph import wait_until


def test_rclpy_still_dies_on_an_unavailable_transition_id() -> None:
    contexts = [Context(), Context()]
    for context in contexts:
        rclpy.init(context=context)
    name = f"pacman_unguarded_{os.getpid()}"
    managed = LifecycleNode(name, context=contexts[0])
    caller = Node(f"pacman_guard_caller_{os.getpid()}", context=contexts[1])
    executors = [SingleThreadedExecutor(context=c) for c in contexts]
    executors[0].add_node(managed)
    executors[1].add_node(caller)
    crashed: list[BaseException] = []

    def serve() -> None:
        try:
            executors[0].spin()
        except Exception as err:  # what the bug does: the service callback's error ends the node's executor
            crashed.append(err)

    threads = [threading.Thread(target=serve, daemon=True), threading.Thread(target=executors[1].spin, daemon=True)]
    for thread in threads:
        thread.start()
    try:
        client = caller.create_client(ChangeState, f"/{name}/change_state")
        assert client.wait_for_service(timeout_sec=20), "the unguarded node's change_state service"
        future = client.call_async(ChangeState.Request(transition=Transition(id=Transition.TRANSITION_ACTIVATE)))
        wait_until(lambda: crashed or future.done(), 20, "the node to crash or to answer")
        assert not future.done(), (
            "rclpy answered an unavailable transition id without crashing: ros2/rclpy PR 1319 (issue 1209) is in "
            "this wheel, so refuse_unavailable_transition_ids (pacman_ros/nodes/lifecycle_guard.py) and its call "
            "in ManagedNode can go"
        )
        assert "ransition" in str(crashed[0]), crashed[0]
    finally:
        for executor in executors:
            executor.shutdown(timeout_sec=2)
        managed.destroy_node()
        caller.destroy_node()
        for context in contexts:
            rclpy.try_shutdown(context=context)
