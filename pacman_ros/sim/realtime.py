"""The real-time clock's decisions without ROS: which action each tick applies, and when the watchdog trips.

Zero-order hold: each tick applies the newest accepted action again until a newer one comes, also across a
member switch until the new member's first action. Once the held action is older than the watchdog timeout
(or none came yet), a tick applies the safe action (zeros, clipped to the action space) instead; the
watchdog reports once when that starts and once when actions are back. The sim node (sim_bridge/node.py)
owns the clock and turns the reports into log lines and /diagnostics; here a test drives them without DDS.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pacman_ros.sim.episodes import SimEpisodes, StepOutcome


@dataclass(frozen=True)
class WatchdogChange:
    """The watchdog tripped (the safe action starts) or cleared (a member's actions are back)."""

    tripped: bool
    message: str  # one line, for the log and /diagnostics


class ActionHold:
    """The action a real-time sim holds between ticks, and the watchdog over its age."""

    def __init__(self, episodes: SimEpisodes, report: Callable[[WatchdogChange], None]) -> None:
        self.episodes = episodes
        self.report = report  # called before the tick's step, so the episode it reads is the one judged
        self.action: np.ndarray | None = None  # None: no action yet, or the last one was invalid
        self.member = -1
        self.stamp = (-1, 0)  # (episode, step) the held action answered
        self.held_at = 0.0  # when it came (0: never)
        self.fresh = False  # it came after the last tick
        self.watchdog_active = False
        # Counters (what the node's status reports).
        self.safe_steps = 0
        self.fresh_ticks = 0  # ticks that applied an action received since the tick before

    def offer(self, episode: int, step: int, member: int, action: np.ndarray, now: float) -> bool:
        """Hold an action from the selected member unless it is older than the held one, a second answer of the
        held member to the same step (a resent observation answered twice) or from a future episode; False if
        it was ignored."""
        newer = (
            self.action is None
            or (episode, step) > self.stamp
            or ((episode, step) == self.stamp and member != self.member)
        )
        if not (newer and episode <= self.episodes.episode and self.episodes.member_ok(member)):
            return False
        self.action, self.member, self.stamp, self.held_at, self.fresh = action, member, (episode, step), now, True
        return True

    def answered(self) -> bool:
        """Whether the held action answers the observation sent last (else it may be worth sending again)."""
        return self.action is not None and self.stamp == (self.episodes.episode, self.episodes.step)

    def tick(self, now: float, watchdog_timeout: float) -> None:
        """One real-time step: the held action if fresh enough, else the safe action and a watchdog report."""
        age = now - self.held_at
        if self.action is not None and age <= watchdog_timeout:
            if self.watchdog_active:
                self.watchdog_active = False
                self.report(WatchdogChange(False, f"watchdog: actions from member {self.member} are back"))
            if self.fresh:
                self.fresh_ticks += 1
                self.fresh = False
            self._step(self.action, self.member)
            return
        self.safe_steps += 1
        if not self.watchdog_active:
            self.watchdog_active = True
            waited = f"for {age:.3f} s" if self.held_at else "yet"
            self.report(
                WatchdogChange(
                    True,
                    f"watchdog: no valid action from member {self.episodes.gate} {waited} "
                    f"(timeout {watchdog_timeout:g} s): applying the safe action (zeros)",
                )
            )
        self._step(self.episodes.safe_action, -1)

    def _step(self, action: np.ndarray, member: int) -> None:
        if self.episodes.apply(action, member) is StepOutcome.BAD_ACTION:
            self.action = None  # never hold an invalid command; the watchdog applies the safe action
