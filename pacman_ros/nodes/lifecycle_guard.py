"""A managed node answers an unavailable lifecycle transition id with success=false instead of dying.

The rclpy bug this works around: ros2/rclpy issue 1209. rclpy's LifecycleNode checks a transition *label*
against the current state, but hands a transition *id* straight to the state machine, whose RCLError escapes
the change_state service callback and ends the node's executor (a raw `ros2 service call .../change_state`
with id 3, activate, on an unconfigured node kills the node). The fix it waits for is ros2/rclpy PR 1319,
which answers such a request with success=false; rclpy 7.1.6, the Jazzy wheel here, predates it.
tests/graph/test_lifecycle_guard.py checks that the wheel still has the bug and fails once it does not:
then this module and its call in nodes/policy.py can go.

The guard wraps the change_state service: an id the current state does not offer is refused and logged;
everything else goes to rclpy's own handler unchanged."""

from __future__ import annotations

from typing import Any

from lifecycle_msgs.srv import ChangeState
from rclpy.lifecycle import LifecycleNode


def refuse_unavailable_transition_ids(node: LifecycleNode) -> None:
    """Wrap ``node``'s change_state service (a node built without the lifecycle services is left alone)."""
    service = getattr(node, "_service_change_state", None)
    if service is None:
        return
    handle = service.callback

    def guarded(request: ChangeState.Request, response: ChangeState.Response) -> Any:
        wanted = request.transition
        if not wanted.label:
            machine = node._state_machine  # rclpy keeps the state machine on the node, unexported
            offered = {t[0]: t[1] for t in machine.available_transitions}
            if wanted.id not in offered:
                state = machine.current_state[1]
                node.get_logger().warning(
                    f"refused lifecycle transition id {wanted.id} in state {state!r}: it offers "
                    f"{', '.join(f'{i} ({label})' for i, label in sorted(offered.items())) or 'none'}"
                )
                response.success = False
                return response
        return handle(request, response)

    service.callback = guarded
