"""Driving a managed node through lifecycle_msgs' get_state and change_state: pacman-launch and pacman-ctl.

Transitions are asked for by label ("configure", "activate", ...): the node checks a label against its
current state and answers success=false for one that is not available (ids are guarded the same way only
in our own nodes, nodes/lifecycle_guard.py; a label works with any managed node).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.node import Node
from rclpy.task import Future

TRANSITIONS = ("configure", "activate", "deactivate", "cleanup", "shutdown")
STATE_RETRY_S = 2.0  # get_state is asked again after this long without an answer


class LifecycleError(Exception):
    """A lifecycle service that did not answer in time."""


class LifecycleClient:
    """get_state / change_state of one node; ``wait`` serves ``node`` until a future is done (or the timeout)."""

    def __init__(self, node: Node, target: str, wait: Callable[[Future, float], bool] | None = None) -> None:
        """``target``: a node name, relative to ``node``'s namespace (the graph's), or absolute."""
        self.target = target
        self.get = node.create_client(GetState, f"{target}/get_state")
        self.change = node.create_client(ChangeState, f"{target}/change_state")
        self.wait = wait or _poll

    def ready(self, timeout_s: float) -> bool:
        """Whether both services are discovered within ``timeout_s``."""
        return self.get.wait_for_service(timeout_sec=timeout_s) and self.change.wait_for_service(timeout_sec=timeout_s)

    def state(self, timeout_s: float) -> str:
        """The node's current state label (e.g. "inactive").

        Asked again every ``STATE_RETRY_S`` until ``timeout_s``: right after discovery a server can answer
        before it has matched the client's response reader, and Fast DDS then drops the answer ("failed to
        send response (timeout)"). A get_state is safe to repeat; a transition is not, and is asked once."""
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            future = self.get.call_async(GetState.Request())
            if self.wait(future, min(STATE_RETRY_S, left)) and future.result() is not None:
                return str(future.result().current_state.label)
            self.get.remove_pending_request(future)
        raise LifecycleError(f"{self.target}/get_state did not answer within {timeout_s:g} s")

    def transition(self, label: str, timeout_s: float) -> bool:
        """Ask for one transition; whether the node made it."""
        future = self.change.call_async(ChangeState.Request(transition=Transition(label=label)))
        if not self.wait(future, timeout_s) or future.result() is None:
            raise LifecycleError(f"{self.target}/change_state ({label}) did not answer within {timeout_s:g} s")
        return bool(future.result().success)


def _poll(future: Future, timeout_s: float) -> bool:
    """For a node spun by another thread: wait for the future without spinning."""
    deadline = time.monotonic() + timeout_s
    while not future.done() and time.monotonic() < deadline:
        time.sleep(0.01)
    return future.done()
