"""A stand-in for the sim node's publishers: an EpisodeSink that records what the episodes report."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pacman_ros.sim.episodes import EpisodeOutcome, SimEpisodes


@dataclass
class Recorder:
    """An EpisodeSink that keeps every event in order."""

    episodes: SimEpisodes | None = None
    events: list[tuple] = field(default_factory=list)

    def observation(self, obs: np.ndarray, reward: float, terminated: bool, truncated: bool, success: bool) -> None:
        assert self.episodes is not None
        self.events.append(("obs", self.episodes.episode, self.episodes.step, truncated))

    def stepped(self) -> None:
        self.events.append(("stepped",))

    def result(self, outcome: EpisodeOutcome) -> None:
        self.events.append(("result", outcome))

    def fault(self, reason: str) -> None:
        self.events.append(("fault", reason))

    def info(self, message: str) -> None:
        self.events.append(("info", message))

    def refusal(self, message: str) -> None:
        self.events.append(("refusal", message))

    def kinds(self) -> list[str]:
        return [e[0] for e in self.without_info()]

    def without_info(self) -> list[tuple]:
        return [e for e in self.events if e[0] != "info"]
