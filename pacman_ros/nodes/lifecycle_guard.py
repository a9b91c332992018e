"""A pacman managed node's lifecycle scaffolding, written once for the policy nodes and the robot bridge
(``ManagedNode``), and the guard every one of them gets: a transition id the state does not offer is answered
with success=false instead of killing the node.

``ManagedNode`` holds what both nodes did alike: the read-only ``autostart`` parameter (configure and activate
at start-up, exiting with code 2 when configure fails; or wait unconfigured for pacman-launch or pacman-ctl
lifecycle), why the last configure failed (logged, on /diagnostics, in the status), shutdown ending the control
loop, and the node's state label. The label is the node's own rather than rclpy's state machine's: each
transition callback sets it once its work is done, so the control loop reads "active" as soon as on_activate has
run (rclpy's machine says "activating" until the callback returns), and a status sent during a long configure
says "unconfigured". A subclass makes ``self.hot`` (its control loop) and ``self.diagnostics`` before it calls
``start``, and its loop calls ``raise_failed_configure`` when it ends.

The rclpy bug the guard works around: ros2/rclpy issue 1209. rclpy's LifecycleNode checks a transition *label*
against the current state, but hands a transition *id* straight to the state machine, whose RCLError escapes
the change_state service callback and ends the node's executor (a raw `ros2 service call .../change_state`
with id 3, activate, on an unconfigured node kills the node). The fix it waits for is ros2/rclpy PR 1319,
which answers such a request with success=false; rclpy 7.1.6, the Jazzy wheel here, predates it.
tests/graph/test_lifecycle_guard.py checks that the wheel still has the bug and fails once it does not:
then ``refuse_unavailable_transition_ids`` and its call in ``ManagedNode`` can go.

The guard wraps the change_state service: an id the current state does not offer is refused and logged;
everything else goes to rclpy's own handler unchanged."""

from __future__ import annotations

from typing import Any

from lifecycle_msgs.srv import ChangeState
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.parameter import Parameter

from pacman_ros.nodes.diagnostics import ERROR, Diagnostics
from pacman_ros.nodes.hot_path import HotLoop
from pacman_ros.nodes.parameters import declare
from pacman_ros.nodes.policy_status import ACTIVE
from pacman_ros.nodes.runner import ConfigurationError

# The state labels a managed node reports (rclpy's primary states); ACTIVE is the policies' status contract's.
UNCONFIGURED, INACTIVE, FINALIZED = "unconfigured", "inactive", "finalized"
__all__ = ["ACTIVE", "FINALIZED", "INACTIVE", "UNCONFIGURED", "ManagedNode", "refuse_unavailable_transition_ids"]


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


class ManagedNode(LifecycleNode):
    """A guarded LifecycleNode with the scaffolding above; the subclass does the work of each transition."""

    hot: HotLoop  # made by the subclass: shutdown wakes it
    diagnostics: Diagnostics  # made by the subclass: a failed configure is reported on it

    def __init__(self, node_name: str, parameter_overrides: list[Parameter] | None = None) -> None:
        super().__init__(node_name, parameter_overrides=parameter_overrides)
        refuse_unavailable_transition_ids(self)
        self.state = UNCONFIGURED  # the lifecycle state label, for the control loop and the status
        self.configure_error = ""  # why the last configure failed ("" once one succeeded)
        self.finished = False  # shut down through the lifecycle: the control loop ends

    def declare_autostart(self) -> bool:
        """The read-only ``autostart`` parameter."""
        return declare(
            self,
            "autostart",
            True,
            "Configure and activate at start-up (exit with code 2 if configure fails); false: wait unconfigured "
            "for a lifecycle manager (pacman-launch, pacman-ctl lifecycle).",
            read_only=True,
        )

    def start(self, autostart: bool, who: str = "") -> None:
        """The end of the constructor: configure and activate (ConfigurationError with the reason if configure
        fails), or wait unconfigured; ``who`` begins the waiting line ("member 1: ")."""
        if autostart:
            if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                raise ConfigurationError(self.configure_error)
            self.trigger_activate()
        else:
            self.get_logger().info(f"{who}unconfigured, waiting for a lifecycle manager")

    def configure_failed(self, reason: str) -> TransitionCallbackReturn:
        """on_configure's answer when it cannot configure: say why (log, /diagnostics, status); stay unconfigured."""
        self.configure_error = reason
        self.get_logger().error(f"configure failed: {reason}")
        self.diagnostics.publish(ERROR, f"configure failed: {reason}", part="lifecycle")
        return TransitionCallbackReturn.FAILURE

    def configured(self) -> None:
        """on_configure succeeded: inactive, and no configure error any more."""
        self.configure_error, self.state = "", INACTIVE

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """End the control loop: the process exits (with code 2 if it never configured)."""
        self.state, self.finished = FINALIZED, True
        self.hot.wake()
        return TransitionCallbackReturn.SUCCESS

    def raise_failed_configure(self) -> None:
        """When the control loop ends: a node shut down through the lifecycle after its configure failed exits
        with code 2 (ConfigurationError), as one that autostarted would have."""
        if self.finished and self.configure_error:
            raise ConfigurationError(self.configure_error)
