"""pacman-demo's script: the tasks it plays on the committee, what the graph did on each, and the offline oracle.

One training target per member (its cluster's median), two held-out targets and one target outside every
epsilon-ball; ``oracle`` evaluates every member on every scripted task offline (the paper's best-member
oracle), the one place pacman-demo loads training code.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pacman_ros.committee.manifest import Manifest
from pacman_ros.tasks.registry import get_family


@dataclass(frozen=True)
class ScriptedTask:
    task_id: str
    target: float
    kind: str  # "train", "test" or "out of cover"


@dataclass
class TaskRun:
    """What the graph did on one scripted task."""

    task: ScriptedTask
    member: int = -1
    covered: bool = False
    distance: float = float("nan")
    episode_return: float = float("nan")
    length: int = 0
    episode: int = -1  # the sim's episode number (observations and actions carry it)
    steps: int = 0  # the latest step seen live (the swap waits for it)
    velocities: list[float] = field(default_factory=list)  # from the recording
    members: list[int] = field(default_factory=list)  # the member whose action led to each state, from the recording
    oracle_member: int = -1
    oracle_return: float = float("nan")

    @property
    def tracking_error(self) -> float:
        """Mean |velocity - target| over the second half of the episode."""
        half = np.asarray(self.velocities[len(self.velocities) // 2 :])
        return float(np.mean(np.abs(half - self.task.target))) if half.size else float("nan")


def out_of_cover_target(manifest: Manifest, low: float = 0.0, high: float = 3.0) -> float | None:
    """The target in [low, high] farthest from every representative, if it lies outside every ball."""
    grid = np.round(np.linspace(low, high, 3001), 3)
    distance = np.min(np.abs(grid[:, None] - manifest.representatives[None, :, 0]), axis=1)
    best = int(np.argmax(distance))
    return float(grid[best]) if distance[best] > manifest.epsilon else None


def script(manifest: Manifest) -> list[ScriptedTask]:
    """One training target per member (its cluster's median), two held-out targets, one uncovered target."""
    params = {t.task_id: float(t.params[0]) for t in manifest.tasks}
    split = {t.task_id: t.split for t in manifest.tasks}
    chosen: list[ScriptedTask] = []
    for member in manifest.members:
        ids = sorted((i for i in member.tasks if split[i] == "train"), key=params.__getitem__)
        if ids:
            task_id = ids[len(ids) // 2]
            chosen.append(ScriptedTask(task_id, params[task_id], "train"))
    held_out = sorted(
        (t for t in get_family(manifest.family).tasks("test") if manifest.select(t.params).covered),
        key=lambda t: float(t.params[0]),
    )
    for t in (held_out[len(held_out) // 4], held_out[3 * len(held_out) // 4]) if held_out else ():
        chosen.append(ScriptedTask(t.task_id, float(t.params[0]), "test"))
    outside = out_of_cover_target(manifest)
    if outside is not None:
        chosen.append(ScriptedTask(f"vel_{outside:.3f}", outside, "out of cover"))
    return chosen


def oracle(committee: Path, runs: list[TaskRun]) -> None:
    """Every member on every scripted task, offline and deterministic: the paper's best-member oracle."""
    from pacman_ros.rl.evaluate import evaluate_committee

    results = evaluate_committee(committee, episodes=1, task_ids=[r.task.task_id for r in runs])
    for run, result in zip(runs, results, strict=True):
        run.oracle_member, run.oracle_return = result.oracle, result.oracle_score.mean_return
