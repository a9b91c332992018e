"""When the robot bridge may act: a watchdog over every input, and the command each control tick sends.

Every input (each topic of the layout, and the committee's actions) is judged at each control tick. An
input is unhealthy while its newest message is older than ``stale_periods`` control periods (a silent
sensor, a stopped policy), or could not be read (NaN, a joint missing). With the default of two periods, an
input that stops is caught at the latest two periods after the first message it missed (when it publishes
at least at the control rate); a NaN at the next tick. While any input is unhealthy the bridge sends the
safe command (``on_stale: stop``) or the last command it sent (``hold``); nothing at all until enabled.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

STOP, HOLD = "stop", "hold"
ON_STALE = (STOP, HOLD)
NO_MESSAGE = "no message yet"


@dataclass(frozen=True)
class InputChange:
    """An input turned unhealthy (with the reason) or healthy again, at one tick."""

    name: str
    healthy: bool
    message: str  # one line, for the log and /diagnostics


class InputWatchdog:
    """Per input: when its last usable message came, or why the newest one was not usable."""

    def __init__(self, inputs: Sequence[str]) -> None:
        self.inputs = tuple(inputs)
        self._usable_at: dict[str, float | None] = dict.fromkeys(self.inputs)
        self._problem = dict.fromkeys(self.inputs, NO_MESSAGE)
        self.faults: dict[str, str] = {}  # unhealthy inputs -> why, as of the last tick

    def seen(self, name: str, now: float, problem: str = "") -> None:
        """A message of input ``name`` came at ``now``; ``problem`` says why it cannot be used ("": it can)."""
        if problem:
            self._problem[name] = problem
        else:
            self._usable_at[name], self._problem[name] = now, ""

    def judge(self, now: float, max_age: float) -> list[InputChange]:
        """At a control tick: which inputs changed health since the last tick."""
        changes = []
        for name in self.inputs:
            usable_at = self._usable_at[name]
            reason = self._problem[name]
            if not reason and usable_at is not None and now - usable_at > max_age:
                reason = f"silent for {now - usable_at:.3f} s (stale after {max_age:g} s)"
            if reason and name not in self.faults:
                changes.append(InputChange(name, False, f"input {name}: {reason}"))
            elif not reason and name in self.faults:
                changes.append(InputChange(name, True, f"input {name}: back"))
            if reason:
                self.faults[name] = reason
            else:
                self.faults.pop(name, None)
        return changes

    @property
    def healthy(self) -> bool:
        return not self.faults


def tick_command(
    enabled: bool, healthy: bool, last_sent: np.ndarray | None, on_stale: str, safe: np.ndarray
) -> np.ndarray | None:
    """What a control tick sends by itself: nothing while disabled, nor while every input is healthy (each
    action's command goes out as it comes); otherwise the safe command (stop) or the last one sent (hold; the
    safe one if none was sent yet)."""
    if not enabled or healthy:
        return None
    if on_stale == HOLD and last_sent is not None:
        return last_sent
    return safe
