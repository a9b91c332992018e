"""The lifecycle state of each member's policy node, as the selector learns it: from the lifecycle itself.

Each policy node (``pacman_policy_<k>``, a managed node) publishes every transition on its
``~/transition_event`` (lifecycle_msgs/TransitionEvent) and answers ``~/get_state``. The selector listens
to the events and asks get_state, which covers what events cannot: a selector that starts after the
policies, and a policy that restarted and configured itself before the selector's subscription matched. It
asks a member whose state it has not heard once a status period, and the others once every ``ASK_EVERY``
(a missed restart is learnt within that): each request wakes the member's executor, which in a composed
process rebuilds one wait set over every member's services (about 1 ms of CPU per request with K=8,
docs/benchmarks.md). Nothing is read from /diagnostics.
"""

from __future__ import annotations

from functools import partial

from lifecycle_msgs.msg import TransitionEvent
from lifecycle_msgs.srv import GetState
from rclpy.client import Client
from rclpy.node import Node
from rclpy.subscription import Subscription
from rclpy.task import Future

from pacman_ros.nodes.names import policy_node
from pacman_ros.nodes.qos import EVENTS

GIVE_UP_AFTER = 5  # refreshes a get_state request may stay unanswered (its node died?) before it is asked again
ASK_EVERY = 10  # refreshes between two get_state requests to a member whose state was heard


class MemberStates:
    """Member -> lifecycle state label (active, inactive, unconfigured, ...) of the members whose node answered."""

    def __init__(self, node: Node, k: int) -> None:
        self.node = node
        self.states: dict[int, str] = {}
        self._clients: dict[int, Client] = {}
        self._subscriptions: dict[int, Subscription] = {}
        self._pending: dict[int, tuple[Future, int]] = {}  # the unanswered request, and refreshes since it went
        self._quiet: dict[int, int] = {}  # refreshes since the member's state was last heard
        for member in range(k):
            self.track(member)

    def track(self, member: int) -> None:
        """Follow ``member``'s node too (a member grown while the graph runs); nothing if it is followed."""
        if member in self._clients:
            return
        name = policy_node(member)  # relative: the policy nodes of this selector's namespace
        self._subscriptions[member] = self.node.create_subscription(
            TransitionEvent,
            f"{name}/transition_event",
            partial(self._on_event, member),
            EVENTS,
        )
        self._clients[member] = self.node.create_client(GetState, f"{name}/get_state")

    def forget(self, member: int) -> None:
        """Stop following ``member``'s node (a grown member undone)."""
        if member not in self._clients:
            return
        pending, _ = self._pending.pop(member, (None, 0))
        client = self._clients.pop(member)
        if pending is not None and not pending.done():
            client.remove_pending_request(pending)
        self.node.destroy_client(client)
        self.node.destroy_subscription(self._subscriptions.pop(member))
        self.states.pop(member, None)
        self._quiet.pop(member, None)

    def _heard(self, member: int, label: str) -> None:
        self.states[member] = label
        self._quiet[member] = 0

    def _on_event(self, member: int, event: TransitionEvent) -> None:
        self._heard(member, event.goal_state.label)

    def refresh(self) -> None:
        """Ask the get_state of each reachable member not heard from (one heard from: every ``ASK_EVERY`` calls),
        not one whose last request is still unanswered, for a while."""
        for member, client in self._clients.items():
            future, waited = self._pending.get(member, (None, 0))
            if future is not None and not future.done() and waited < GIVE_UP_AFTER:
                self._pending[member] = (future, waited + 1)
                continue
            if future is not None and not future.done():
                client.remove_pending_request(future)
            if member in self.states:
                self._quiet[member] = quiet = self._quiet.get(member, 0) + 1
                if quiet < ASK_EVERY:
                    continue
            if not client.service_is_ready():
                continue
            future = client.call_async(GetState.Request())
            future.add_done_callback(partial(self._on_state, member))
            self._pending[member] = (future, 0)

    def _on_state(self, member: int, done: Future) -> None:
        response = done.result()
        if response is not None:
            self._heard(member, response.current_state.label)
