"""Input-to-command latency: how long the robot waits between a state it reported and the command that answers it.

The bridge marks each observation it sends with the time its tick began: the arrival of the ``tick_on`` message
that made the tick (the bridge's callback got it), or the timer's tick. When the selected member's answer to that
observation goes out as a command, the time since that mark is one sample. The last ``window`` samples give the
percentiles /diagnostics reports; observations never answered (another member was selected, the robot disabled)
leave no sample.
"""

from __future__ import annotations

from collections import OrderedDict, deque

import numpy as np

WINDOW = 3000  # one minute of samples at 50 Hz
PENDING = 16  # observations still waiting for their answer (a member answers the newest; older ones are dropped)


class CommandLatency:
    """Samples of the time from a tick's start to the command answering its observation (seconds, monotonic)."""

    def __init__(self, window: int = WINDOW) -> None:
        self.samples: deque[float] = deque(maxlen=window)
        self.pending: OrderedDict[int, float] = OrderedDict()

    def ticked(self, step: int, since: float) -> None:
        """The observation of ``step`` went out; its tick began at ``since``."""
        self.pending[step] = since
        while len(self.pending) > PENDING:
            self.pending.popitem(last=False)

    def commanded(self, step: int, now: float) -> None:
        """The command answering the observation of ``step`` went out at ``now`` (a second answer adds nothing)."""
        since = self.pending.pop(step, None)
        if since is not None:
            self.samples.append(now - since)

    def summary(self) -> dict[str, float | int]:
        """p50, p99 and max in milliseconds over the window, and how many samples it holds (none: no keys but it)."""
        samples = np.fromiter(list(self.samples), dtype=np.float64)
        if samples.size == 0:
            return {"input_to_command_samples": 0}
        p50, p99 = np.percentile(samples, [50, 99]) * 1e3
        return {
            "input_to_command_p50_ms": round(float(p50), 3),
            "input_to_command_p99_ms": round(float(p99), 3),
            "input_to_command_max_ms": round(float(samples.max()) * 1e3, 3),
            "input_to_command_samples": int(samples.size),
        }
