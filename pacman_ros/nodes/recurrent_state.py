"""When a policy node's recurrent member starts its state over, without ROS.

A recurrent ONNX member (policy/onnx_member.py: ``reset_state``, ``rewind``) carries its hidden state from one
observation to the next. The state belongs to one member and one stretch of one episode, so it goes back to zeros
when an episode starts (the observation's episode number changes, or its step is 0), when the member becomes
selected after another (it did not see the steps another member acted on), when it becomes active again, and
after a checkpoint swap. An observation the sim sends again (sim/resend.py: the same episode and step) is answered
from the state it was first answered from, so a resend does not move the state twice. A feed-forward member (the
numpy Policy, a feed-forward ONNX member) has no state: nothing is done for it.
"""

from __future__ import annotations

from typing import Any


class StateKeeper:
    """For one policy node: ``start_over`` on a switch, an activation or a swap; ``before_step`` before each act()
    and ``stepped`` after one that answered."""

    def __init__(self) -> None:
        self.fresh = True  # the next step starts from zeros
        self.last: tuple[int, int] | None = None  # (episode, step) of the last observation answered
        self.resets = 0  # how often a recurrent member's state went back to zeros

    def start_over(self) -> None:
        """The next step starts from zeros: another member acted, the node was inactive, or the weights changed."""
        self.fresh = True

    def before_step(self, policy: Any, episode: int, step: int) -> None:
        """Put ``policy``'s state where the observation (``episode``, ``step``) must be answered from."""
        if not getattr(policy, "recurrent", False):
            return
        if not self.fresh and (episode, step) == self.last:
            policy.rewind()  # sent again: answered from the state it was first answered from
        elif self.fresh or step == 0 or self.last is None or episode != self.last[0]:
            policy.reset_state()
            self.resets += 1

    def stepped(self, episode: int, step: int) -> None:
        """The observation (``episode``, ``step``) was answered: the state moved one step past it."""
        self.fresh = False
        self.last = (episode, step)
