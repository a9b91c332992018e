"""What a training run does around its loop: the progress bar, the recent figures, saving the committee.

The episode log is training_log.py (read without torch by the curves and the reports).

The loop in trainer.py calls these and nothing else, so that each can be read (and changed) alone.
"""

from __future__ import annotations

import sys
from collections import deque
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from pacman_ros.committee.directory import RESUME_NAME, member_checkpoint_name, sha256_file
from pacman_ros.committee.manifest import Manifest, write_manifest
from pacman_ros.rl.resume import save_resume
from pacman_ros.rl.rollout import EpisodeRecord, LockstepRunner
from pacman_ros.rl.sac import EnsembleSAC
from pacman_ros.rl.training_log import EpisodeLog

RECENT_EPISODES = 10  # the window of the progress bar's and the report's per-member figures
POSTFIX_EVERY = 200  # steps between two updates of the progress bar's per-member figures


class RecentEpisodes:
    """Each member's last few episode returns and successes (what the bar shows and the report ends with)."""

    def __init__(self, k: int, has_success: bool) -> None:
        self.has_success = has_success
        self.returns: list[deque[float]] = [deque(maxlen=RECENT_EPISODES) for _ in range(k)]
        self.successes: list[deque[float]] = [deque(maxlen=RECENT_EPISODES) for _ in range(k)]

    def add(self, record: EpisodeRecord) -> None:
        self.returns[record.member].append(record.ret)
        self.successes[record.member].append(float(record.success))

    def mean_returns(self) -> list[float | None]:
        return [float(np.mean(q)) if q else None for q in self.returns]

    def success_rates(self) -> list[float | None]:
        """None per member without a finished episode, or for a family without a success signal."""
        return [float(np.mean(q)) if q and self.has_success else None for q in self.successes]

    def summary(self) -> str:
        text = "ret " + " ".join(f"{np.mean(q):.0f}" if q else "-" for q in self.returns)
        if self.has_success:
            text += " succ " + " ".join(f"{np.mean(q):.0%}" if q else "-" for q in self.successes)
        return text


class Progress:
    """A tqdm bar on stderr over all members' env steps, with each member's recent figures; silent if disabled."""

    def __init__(self, total: int, enabled: bool, recent: RecentEpisodes) -> None:
        self._recent = recent
        self._bar: Any = None
        if enabled:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total, unit="step", unit_scale=True, desc="pacman-train", file=sys.stderr, smoothing=0.05
            )

    def advance(self, step: int, members: int) -> None:
        """One loop step done (``members`` env steps)."""
        if self._bar is None:
            return
        self._bar.update(members)
        if step % POSTFIX_EVERY == 0:
            self._bar.set_postfix_str(self._recent.summary())

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None) -> None:
        if self._bar is not None:
            self._bar.close()


def save_committee(learner: EnsembleSAC, manifest: Manifest, out: Path, family: str) -> Manifest:
    """Every member's checkpoint, then the manifest naming them with their sha256."""
    for j, m in enumerate(manifest.members):
        rel = member_checkpoint_name(j)
        path = learner.save_member(j, out / rel, family)
        m.checkpoint, m.sha256 = rel, sha256_file(path)
    write_manifest(out, manifest)
    return manifest


def save_training(
    learner: EnsembleSAC, runner: LockstepRunner, manifest: Manifest, out: Path, family: str, log: EpisodeLog
) -> Manifest:
    """The exact-resume state, then the committee: a process killed in between leaves a resume state at
    least as new as the checkpoints, and a resume continues from it."""
    save_resume(out / RESUME_NAME, learner, runner, log.flush())
    return save_committee(learner, manifest, out, family)
