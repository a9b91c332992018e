"""Train a committee: cover the family's training tasks, train one SAC member per cluster, write the directory.

    out/committee.yaml           the manifest, with each member's checkpoint and its sha256
    out/members/member_<k>.safetensors
    out/training_log.csv         one row per finished training episode
    out/curves/member_<k>.png    learning curve per member

All K members train side by side as one batched ensemble (sac.py), each on its own cluster's tasks
in turn, with its own environment and replay buffer. Checkpoints (with the critics, so training
can resume) are written every `save_every` steps; running again on the same directory with the
same settings resumes from them. Tasks no representative covers are reported and written to the
manifest; no member trains on them.

``ball_tasks`` (continuous families): each member also trains on that many tasks spread over its
whole epsilon-ball, not only its cluster's training tasks. The selector sends a member every task in
its ball, held-out ones near the edge included, and a member that never saw that edge may not
generalise to it (measured on HalfCheetahVel: docs/training.md).
"""

from __future__ import annotations

import csv
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pacman_ros.committee import build_cover
from pacman_ros.committee.manifest import (MANIFEST_NAME, Manifest, TaskEntry, checkpoint_path, load_manifest,
                                           manifest_from_cover, sha256_file, write_manifest)
from pacman_ros.rl.checkpoint import read_checkpoint
from pacman_ros.rl.rollout import EpisodeRecord, LockstepRunner
from pacman_ros.rl.sac import EnsembleSAC, SACConfig
from pacman_ros.tasks.family import DescriptorError, Task, TaskFamily
from pacman_ros.tasks.registry import get_family

LOG_NAME = "training_log.csv"
LOG_FIELDS = ("member", "task_id", "episode_return", "length", "member_step", "success", "wall_s")
MEMBERS_DIR = "members"
CURVES_DIR = "curves"


class TrainingError(ValueError):
    """Settings that cannot produce a committee (an empty cluster, a directory trained with other settings)."""


@dataclass
class TrainReport:
    """What a training run did."""

    directory: Path
    manifest: Manifest
    steps_per_member: int     # env steps each member has trained in total (including before a resume)
    steps_this_run: int       # env steps per member taken by this run
    env_steps_per_s: float    # this run's throughput, all members together
    uncovered: list[str]      # training task ids no member covers
    final_returns: list[float | None]  # per member, mean return of its last 10 episodes (None if none finished)
    final_success: list[float | None]  # per member, success rate of its last 10 episodes (None: no success signal)


def member_checkpoint_name(index: int) -> str:
    return f"{MEMBERS_DIR}/member_{index}.safetensors"


def training_tasks(family: TaskFamily, task_ids: Sequence[str] | None = None) -> list[Task]:
    """The family's training split, or the named tasks (any the family knows; DescriptorError otherwise)."""
    if task_ids is None:
        return family.tasks("train")
    if len(set(task_ids)) != len(task_ids) or not task_ids:
        raise TrainingError(f"expected distinct task ids to train on; got {list(task_ids)}")
    return [family.get_task(t) for t in task_ids]


def cover_manifest(family: TaskFamily, k: int, epsilon: float, method: str, norm: str, seed: int,
                   task_ids: Sequence[str] | None = None) -> Manifest:
    """The untrained committee: a cover of the family's training tasks (or of `task_ids`) as a manifest."""
    tasks = training_tasks(family, task_ids)
    params = np.stack([t.params for t in tasks])
    cover = build_cover(params, k, epsilon, method=method, norm=norm, seed=seed)  # type: ignore[arg-type]
    entries = [TaskEntry(t.task_id, t.params, "train") for t in tasks]
    manifest = manifest_from_cover(cover, family.name, entries, method, seed)
    empty = [m.index for m in manifest.members if not m.tasks]
    if empty:
        raise TrainingError(f"members {empty} cover no training task (K={k}, epsilon={epsilon}, method={method}): "
                            "a member needs tasks to train on; use a larger epsilon, a smaller K or another method")
    return manifest


def _same_settings(m: Manifest, family: str, k: int, epsilon: float, method: str, norm: str, seed: int,
                   task_ids: list[str]) -> bool:
    return ((m.family, m.k, m.method, m.norm, m.seed) == (family, k, method, norm, seed)
            and np.isclose(m.epsilon, epsilon) and [t.task_id for t in m.tasks] == task_ids)


def train_committee(family_name: str, k: int, epsilon: float, method: str, steps: int, out: str | Path, *,
                    seed: int = 0, norm: str = "linf", config: SACConfig | None = None, save_every: int = 0,
                    progress: bool = True, force: bool = False,
                    on_episode: Callable[[EpisodeRecord], None] | None = None,
                    task_ids: Sequence[str] | None = None, ball_tasks: int = 0) -> TrainReport:
    """Cover, train `steps` env steps per member (resuming if `out` holds this committee), write everything.

    force: start afresh even if `out` holds a committee trained with other settings.
    task_ids: train on these tasks of the family instead of its training split (small pipelines, tests).
    ball_tasks: also train each member on this many tasks spread over its epsilon-ball (continuous families).
    """
    from sim_bridge.env import make_env  # the simulators load only when training actually starts

    if steps < 1:
        raise TrainingError(f"steps must be >= 1; got {steps}")
    out = Path(out)
    family = get_family(family_name)
    if ball_tasks < 0:
        raise TrainingError(f"ball_tasks must be >= 0; got {ball_tasks}")
    tasks: list[Task] = list(training_tasks(family, task_ids))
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

    cfg = config or SACConfig(seed=seed)
    envs = [make_env(family, tasks[member_tasks[j][0]], seed=seed * 1000 + j) for j in range(k)]
    space = envs[0].action_space
    obs_dim = envs[0].observation_space.shape[0]
    resumed = any(m.checkpoint for m in manifest.members)
    done = min(read_checkpoint(checkpoint_path(out, m))[0].steps for m in manifest.members) if resumed else 0
    remaining = max(steps - done, 0)
    learner = EnsembleSAC(k, obs_dim, space.shape[0], np.stack([t.params for t in tasks]), space.low, space.high, cfg,
                          capacity=max(remaining, 1))
    if resumed:
        for j, m in enumerate(manifest.members):
            learner.load_member(j, checkpoint_path(out, m), family.name)
    if manifest.uncovered:
        print(f"pacman-train: {len(manifest.uncovered)} training task(s) not covered by any member, not trained on: "
              f"{', '.join(manifest.uncovered)}", file=sys.stderr)

    def assign(env, i: int) -> None:
        env.set_task(tasks[i])

    runner = LockstepRunner(learner, envs, member_tasks, assign, seed=seed * 1000 + done)
    save_every = save_every or max(steps // 10, 1000)
    recent = [deque(maxlen=10) for _ in range(k)]
    recent_success = [deque(maxlen=10) for _ in range(k)]  # the metric of families with success (Meta-World)
    log_path = out / LOG_NAME
    new_log = not log_path.exists() or not resumed
    start = time.perf_counter()
    with open(log_path, "w" if new_log else "a", newline="") as log_file:
        writer = csv.writer(log_file)
        if new_log:
            writer.writerow(LOG_FIELDS)
        bar = _progress(remaining * k, progress)
        try:
            for step in range(1, remaining + 1):
                for r in runner.step():
                    recent[r.member].append(r.ret)
                    recent_success[r.member].append(float(r.success))
                    writer.writerow((r.member, tasks[r.task].task_id, f"{r.ret:.4f}", r.length, r.member_step,
                                     int(r.success), f"{time.perf_counter() - start:.2f}"))
                    if on_episode is not None:
                        on_episode(r)
                if bar is not None:
                    bar.update(k)
                    if step % 200 == 0:
                        text = "ret " + " ".join(f"{np.mean(q):.0f}" if q else "-" for q in recent)
                        if family.has_success:
                            text += " succ " + " ".join(f"{np.mean(q):.0%}" if q else "-" for q in recent_success)
                        bar.set_postfix_str(text)
                if step % save_every == 0 and step < remaining:
                    manifest = _save(learner, manifest, out, family.name)
                    log_file.flush()
        except KeyboardInterrupt:
            _save(learner, manifest, out, family.name)  # Ctrl-C keeps the work done: rerun to resume
            raise
        finally:
            if bar is not None:
                bar.close()
    elapsed = time.perf_counter() - start
    manifest = _save(learner, manifest, out, family.name)
    plot_learning_curves(out, k)
    for env in envs:
        env.close()
    return TrainReport(out, manifest, int(learner.steps.min()), remaining,
                       remaining * k / elapsed if remaining else 0.0, list(manifest.uncovered),
                       [float(np.mean(q)) if q else None for q in recent],
                       [float(np.mean(q)) if q and family.has_success else None for q in recent_success])


def _spread(family: TaskFamily, center: np.ndarray, epsilon: float, n: int) -> list[Task]:
    try:
        return family.ball_tasks(center, epsilon, n)
    except DescriptorError as err:
        raise TrainingError(f"ball_tasks: {err}") from None


def _existing_or_new(out: Path, family: TaskFamily, k: int, epsilon: float, method: str, norm: str, seed: int,
                     force: bool, task_ids: Sequence[str] | None = None) -> Manifest:
    """The committee in `out` when it was made with these settings, else a new cover (written right away)."""
    if (out / MANIFEST_NAME).exists() and not force:
        existing = load_manifest(out)
        wanted = [t.task_id for t in training_tasks(family, task_ids)]
        if not _same_settings(existing, family.name, k, epsilon, method, norm, seed, wanted):
            raise TrainingError(
                f"{out} holds a committee made with other settings (family={existing.family}, k={existing.k}, "
                f"epsilon={existing.epsilon}, method={existing.method}, norm={existing.norm}, seed={existing.seed}); "
                "use another --out or --force to start afresh")
        if all(m.checkpoint for m in existing.members) or not any(m.checkpoint for m in existing.members):
            return existing
        raise TrainingError(f"{out}: only some members have checkpoints; use --force to start afresh")
    manifest = cover_manifest(family, k, epsilon, method, norm, seed, task_ids)
    write_manifest(out, manifest)
    return manifest


def _save(learner: EnsembleSAC, manifest: Manifest, out: Path, family: str) -> Manifest:
    """Every member's checkpoint, then the manifest naming them with their sha256."""
    for j, m in enumerate(manifest.members):
        rel = member_checkpoint_name(j)
        path = learner.save_member(j, out / rel, family)
        m.checkpoint, m.sha256 = rel, sha256_file(path)
    write_manifest(out, manifest)
    return manifest


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="step", unit_scale=True, desc="pacman-train", file=sys.stderr, smoothing=0.05)


def read_training_log(directory: str | Path) -> list[dict[str, str]]:
    with open(Path(directory) / LOG_NAME, newline="") as f:
        return list(csv.DictReader(f))


def plot_learning_curves(directory: str | Path, k: int) -> list[Path]:
    """One PNG per member: episode returns against the member's env steps, with a moving average."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory = Path(directory)
    rows = read_training_log(directory)
    (directory / CURVES_DIR).mkdir(parents=True, exist_ok=True)
    written = []
    for j in range(k):
        mine = [r for r in rows if int(r["member"]) == j]
        x = np.array([int(r["member_step"]) for r in mine])
        y = np.array([float(r["episode_return"]) for r in mine])
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.plot(x, y, ".", alpha=0.35, label="episode return")
        w = min(10, len(y))
        if w > 1:
            ax.plot(x[w - 1:], np.convolve(y, np.ones(w) / w, mode="valid"), "-", label=f"mean of {w}")
        ax.set_xlabel("member env steps")
        ax.set_ylabel("return")
        ax.set_title(f"member {j}")
        ax.legend(loc="lower right")
        fig.tight_layout()
        path = directory / CURVES_DIR / f"member_{j}.png"
        fig.savefig(path, dpi=80)
        plt.close(fig)
        written.append(path)
    return written
