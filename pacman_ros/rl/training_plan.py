"""What a training run will do before it does it: the cover, each member's tasks, where a resume starts.

Everything that can refuse the settings (an empty cluster, a family without ball tasks, a directory
trained with other settings) runs here, before any simulator is built or any file but the new
manifest is written.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pacman_ros.committee import build_cover
from pacman_ros.committee.directory import MANIFEST_NAME, RESUME_NAME, checkpoint_path
from pacman_ros.committee.manifest import Manifest, TaskEntry, load_manifest, manifest_from_cover, write_manifest
from pacman_ros.policy.checkpoint import read_checkpoint
from pacman_ros.tasks.family import DescriptorError, Task, TaskFamily


class TrainingError(ValueError):
    """Settings that cannot produce a committee (an empty cluster, a directory trained with other settings)."""


@dataclass
class TrainingPlan:
    """The committee to train and the task table its members train on."""

    family: TaskFamily
    manifest: Manifest  # the cover (written to the directory already), checkpoints named if resuming
    tasks: list[Task]  # the task table: training tasks, then any ball tasks
    member_tasks: list[list[int]]  # per member, indices into ``tasks``
    done: int  # env steps per member already trained (0 unless resuming)

    @property
    def resumed(self) -> bool:
        """Whether the directory already holds trained members (this run continues them)."""
        return any(m.checkpoint for m in self.manifest.members)


def training_tasks(family: TaskFamily, task_ids: Sequence[str] | None = None) -> list[Task]:
    """The family's training split, or the named tasks (any the family knows; DescriptorError otherwise)."""
    if task_ids is None:
        return family.tasks("train")
    if len(set(task_ids)) != len(task_ids) or not task_ids:
        raise TrainingError(f"expected distinct task ids to train on; got {list(task_ids)}")
    return [family.get_task(t) for t in task_ids]


def cover_manifest(
    family: TaskFamily, k: int, epsilon: float, method: str, norm: str, seed: int, task_ids: Sequence[str] | None = None
) -> Manifest:
    """The untrained committee: a cover of the family's training tasks (or of `task_ids`) as a manifest."""
    tasks = training_tasks(family, task_ids)
    params = np.stack([t.params for t in tasks])
    cover = build_cover(params, k, epsilon, method=method, norm=norm, seed=seed)  # type: ignore[arg-type]
    entries = [TaskEntry(t.task_id, t.params, "train") for t in tasks]
    manifest = manifest_from_cover(cover, family.name, entries, method, seed)
    manifest.control_period_s = family.control_period_s  # the members train on the family's env, at its dt
    empty = [m.index for m in manifest.members if not m.tasks]
    if empty:
        raise TrainingError(
            f"members {empty} cover no training task (K={k}, epsilon={epsilon}, method={method}): "
            "a member needs tasks to train on; use a larger epsilon, a smaller K or another method"
        )
    return manifest


def plan_training(
    family: TaskFamily,
    k: int,
    epsilon: float,
    method: str,
    out: Path,
    *,
    seed: int,
    norm: str,
    force: bool,
    task_ids: Sequence[str] | None,
    ball_tasks: int,
) -> TrainingPlan:
    """The plan for training ``out``: its existing committee when made with these settings, else a new cover."""
    if ball_tasks < 0:
        raise TrainingError(f"ball_tasks must be >= 0; got {ball_tasks}")
    tasks = list(training_tasks(family, task_ids))
    if ball_tasks:  # refuse a family without a continuous task space before anything is written
        _spread(family, tasks[0].params, epsilon, ball_tasks)
    manifest = _existing_or_new(out, family, k, epsilon, method, norm, seed, force, task_ids)
    index_of = {t.task_id: i for i, t in enumerate(tasks)}
    member_tasks = [[index_of[t] for t in m.tasks] for m in manifest.members]
    for j, member in enumerate(manifest.members if ball_tasks else []):
        for task in _spread(family, member.representative, manifest.epsilon, ball_tasks):
            if task.task_id not in index_of:
                index_of[task.task_id] = len(tasks)
                tasks.append(task)
            if index_of[task.task_id] not in member_tasks[j]:
                member_tasks[j].append(index_of[task.task_id])
    trained = all(m.checkpoint for m in manifest.members)
    done = min(read_checkpoint(checkpoint_path(out, m))[0].steps for m in manifest.members) if trained else 0
    return TrainingPlan(family, manifest, tasks, member_tasks, done)


def _spread(family: TaskFamily, center: np.ndarray, epsilon: float, n: int) -> list[Task]:
    try:
        return family.ball_tasks(center, epsilon, n)
    except DescriptorError as err:
        raise TrainingError(f"ball_tasks: {err}") from None


def _same_settings(
    m: Manifest, family: str, k: int, epsilon: float, method: str, norm: str, seed: int, task_ids: list[str]
) -> bool:
    return bool(
        (m.family, m.k, m.method, m.norm, m.seed) == (family, k, method, norm, seed)
        and np.isclose(m.epsilon, epsilon)
        and [t.task_id for t in m.tasks] == task_ids
    )


def _existing_or_new(
    out: Path,
    family: TaskFamily,
    k: int,
    epsilon: float,
    method: str,
    norm: str,
    seed: int,
    force: bool,
    task_ids: Sequence[str] | None = None,
) -> Manifest:
    """The committee in `out` when it was made with these settings, else a new cover (written right away)."""
    if (out / MANIFEST_NAME).exists() and not force:
        # With a resume state the member files are rewritten from it, so they need not match the manifest
        # (a run killed while rewriting them leaves some new, some old).
        existing = load_manifest(out, verify_files=not (out / RESUME_NAME).exists())
        wanted = [t.task_id for t in training_tasks(family, task_ids)]
        if not _same_settings(existing, family.name, k, epsilon, method, norm, seed, wanted):
            raise TrainingError(
                f"{out} holds a committee made with other settings (family={existing.family}, k={existing.k}, "
                f"epsilon={existing.epsilon}, method={existing.method}, norm={existing.norm}, seed={existing.seed}); "
                "use another --out or --force to start afresh"
            )
        missing = [m.checkpoint for m in existing.members if m.checkpoint and not (out / m.checkpoint).is_file()]
        if missing and not (out / RESUME_NAME).exists():
            # Trial weights stay out of git: a clone or copy of a run directory has the manifest, not them.
            raise TrainingError(
                f"{out}: the committee names trained members whose files are not there ({', '.join(missing)}); "
                "restore them to resume, or start afresh (--force, or for an experiment trial delete its directory)"
            )
        if all(m.checkpoint for m in existing.members) or not any(m.checkpoint for m in existing.members):
            return existing
        raise TrainingError(f"{out}: only some members have checkpoints; use --force to start afresh")
    manifest = cover_manifest(family, k, epsilon, method, norm, seed, task_ids)
    write_manifest(out, manifest)
    return manifest
