"""When a lock-step sim sends an unanswered observation again, without ROS.

A lost observation or action (a lossy link: Wi-Fi, a congested switch) would otherwise stall a step
for the whole ``action_timeout``, which is sized for a policy that starts late (0.5 s): at 5 % loss
per packet the lock-step rate fell from 832 to 49 steps/s. So the observation goes out again after
``resend_after`` and then after twice as long each time (exponential backoff, as TCP retransmits: a
slow policy is asked a few more times, not flooded). ``action_timeout`` still ends the wait: the
sim counts and reports it, and the schedule starts over.

On a loaded machine answers are slow rather than lost, and asking again would only double the
policies' work. So the first resend waits for ``RESEND_FACTOR`` times the smoothed answer time too
(``AnswerTime``, as TCP's smoothed round-trip time sets its retransmission timeout), and, as in
Karn's algorithm, an answer to an observation sent twice is not timed.
"""

from __future__ import annotations

import enum
import math

RESEND_FACTOR = 3.0  # the first resend waits for this many smoothed answer times at least
SMOOTHING = 0.125  # weight of a new answer time (TCP's SRTT gain)


class AnswerTime:
    """The smoothed time from sending an observation to taking its answer."""

    def __init__(self) -> None:
        self.smoothed = 0.0  # 0: no answer timed yet

    def observe(self, seconds: float) -> None:
        self.smoothed = seconds if self.smoothed == 0.0 else (1.0 - SMOOTHING) * self.smoothed + SMOOTHING * seconds

    def resend_after(self, floor: float) -> float:
        """When to send an unanswered observation first: ``floor`` (the resend_after parameter; 0 turns resends
        off), or later where answers are slow."""
        return max(floor, RESEND_FACTOR * self.smoothed) if floor > 0.0 else 0.0


class Due(enum.Enum):
    NOTHING = enum.auto()
    RESEND = enum.auto()  # a quiet resend: a packet was probably lost
    TIMEOUT = enum.auto()  # action_timeout passed without an answer: report it, resend, start over


class ResendSchedule:
    """Deadlines of one wait for an answer."""

    def __init__(self) -> None:
        self.started = 0.0
        self.resent = False  # this wait sent the observation again: its answer is not timed
        self.timeout_at = math.inf
        self.resend_at = math.inf
        self.gap = 0.0

    def restart(self, now: float, resend_after: float, action_timeout: float) -> None:
        """A new wait from ``now`` (a step was taken, a selection came, a timeout was reported)."""
        self.started, self.resent = now, False
        self.timeout_at = now + action_timeout
        self.gap = resend_after
        self.resend_at = now + resend_after if 0.0 < resend_after < action_timeout else math.inf

    @property
    def deadline(self) -> float:
        """The next time something is due."""
        return min(self.resend_at, self.timeout_at)

    def due(self, now: float) -> Due:
        """What is due at ``now``; a resend moves the next one twice as far out."""
        if now >= self.timeout_at:
            return Due.TIMEOUT
        if now >= self.resend_at:
            self.gap *= 2.0
            self.resend_at = now + self.gap if now + self.gap < self.timeout_at else math.inf
            self.resent = True
            return Due.RESEND
        return Due.NOTHING
