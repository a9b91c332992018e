"""Train a committee: cover the family's training tasks, train one SAC member per cluster, write the directory.

the committee directory's layout is committee/directory.py's. The run reads top to bottom: the plan
(training_plan.py: cover, task table, resume point), the set-up (_setup_learner: environments, learner,
resume state), the loop below, and around it the callbacks (training_callbacks.py: episode log, progress
bar, saving), the TensorBoard event files per member (training_board.py), the CPU seconds a budget counts
(cpu_clock.py) and the learning curves (curves.py).

All K members train side by side as one batched ensemble (sac.py), each on its own cluster's tasks
in turn, with its own environment and replay buffer. Checkpoints and the exact-resume state
(resume.py: replay buffers, optimiser moments, RNG states, running episodes) are written every
`save_every` steps; running again on the same directory with the same settings continues exactly
where the last save left off (from the checkpoints alone, refilling the buffers, where a directory
has no resume state). Tasks no representative covers are reported and written to the
manifest; no member trains on them.

``ball_tasks`` (continuous families): each member also trains on that many tasks spread over its
whole epsilon-ball, not only its cluster's training tasks. The selector sends a member every task in
its ball, held-out ones near the edge included, and a member that never saw that edge may not
generalise to it (measured on HalfCheetahVel: docs/training.md).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np
import torch
from gymnasium.spaces import Box

from pacman_ros.committee.directory import RESUME_NAME, checkpoint_path
from pacman_ros.committee.manifest import Manifest
from pacman_ros.rl.cpu_clock import CpuClock
from pacman_ros.rl.curves import plot_learning_curves
from pacman_ros.rl.resume import ResumePoint, load_resume
from pacman_ros.rl.rollout import EpisodeRecord, LockstepRunner
from pacman_ros.rl.sac import EnsembleSAC, SACConfig
from pacman_ros.rl.sac_config import run_config
from pacman_ros.rl.training_board import BOARD_EVERY, TrainingBoard
from pacman_ros.rl.training_callbacks import Progress, RecentEpisodes, save_training
from pacman_ros.rl.training_log import EpisodeLog
from pacman_ros.rl.training_plan import TrainingError, TrainingPlan, plan_training
from pacman_ros.tasks.registry import get_family

if TYPE_CHECKING:
    from pacman_ros.sim.env import TaskEnv

__all__ = ["TrainReport", "TrainingError", "train_committee"]


@dataclass
class TrainReport:
    """What a training run did."""

    directory: Path
    manifest: Manifest
    steps_per_member: int  # env steps each member has trained in total (including before a resume)
    steps_this_run: int  # env steps per member taken by this run
    env_steps_per_s: float  # this run's throughput, all members together
    uncovered: list[str]  # training task ids no member covers
    final_returns: list[float | None]  # per member, mean return of its last 10 episodes (None if none finished)
    final_success: list[float | None]  # per member, success rate of its last 10 episodes (None: no success signal)
    cpu_seconds: float  # CPU seconds of the training process over the whole training, at its last save
    matmul_dtype: str  # what the hidden layers multiplied in (SACConfig.matmul_dtype resolved on this machine)
    threads: int  # torch intra-op threads the training ran with


def train_committee(
    family_name: str,
    k: int,
    epsilon: float,
    method: str,
    steps: int,
    out: str | Path,
    *,
    seed: int | None = None,
    norm: str = "linf",
    config: SACConfig | None = None,
    save_every: int = 0,
    progress: bool = True,
    force: bool = False,
    on_episode: Callable[[EpisodeRecord], None] | None = None,
    task_ids: Sequence[str] | None = None,
    ball_tasks: int = 0,
    cpu_seconds: float | None = None,
) -> TrainReport:
    """Cover, train `steps` env steps per member (resuming if `out` holds this committee), write everything.

    cpu_seconds: also stop once the training process has used this many CPU seconds over the whole training
    (earlier runs of a resume included; cpu_clock.py), whichever comes first: a compute budget.

    seed: the run's seed where no config is given; a config carries its own (SACConfig.seed, the one owner: the
    cover, the environments and torch all follow it), and another seed here is refused (sac_config.run_config).
    force: start afresh even if `out` holds a committee trained with other settings.
    task_ids: train on these tasks of the family instead of its training split (small pipelines, tests).
    ball_tasks: also train each member on this many tasks spread over its epsilon-ball (continuous families).
    """
    if steps < 1:
        raise TrainingError(f"steps must be >= 1; got {steps}")
    if cpu_seconds is not None and not cpu_seconds > 0:
        raise TrainingError(f"cpu_seconds must be > 0; got {cpu_seconds}")
    cfg = run_config(config, seed)
    out = Path(out)
    family = get_family(family_name)
    plan = plan_training(
        family, k, epsilon, method, out, seed=cfg.seed, norm=norm, force=force, task_ids=task_ids, ball_tasks=ball_tasks
    )
    manifest, tasks = plan.manifest, plan.tasks

    members = _setup_learner(plan, k, steps, out, cfg)
    learner, runner, point = members.learner, members.runner, members.point
    first = point.steps if point else plan.done  # member steps already trained
    remaining = max(steps - first, 0)
    save_every = save_every or max(steps // 10, 1000)
    recent = RecentEpisodes(k, family.has_success)
    clock = CpuClock(out, plan.resumed)
    taken, spent = 0, clock.carried

    def save() -> Manifest:
        nonlocal spent
        saved = save_training(learner, runner, manifest, out, family.name, log)
        spent = clock.save(int(learner.steps.min()))
        board.flush()
        return saved

    start = time.perf_counter()
    keep = point.log_bytes if point else None
    with (
        EpisodeLog(out, tasks, plan.resumed, keep) as log,
        Progress(remaining * k, progress, recent) as bar,
        TrainingBoard(out, k, first) as board,
    ):
        try:
            for step in range(1, remaining + 1):
                if cpu_seconds is not None and clock.used() >= cpu_seconds:
                    break
                taken = step
                for record in runner.step():
                    recent.add(record)
                    log.write(record)
                    board.episode(record)
                    if on_episode is not None:
                        on_episode(record)
                bar.advance(step, k)
                if (first + step) % BOARD_EVERY == 0:
                    board.losses(learner, first + step)
                if step % save_every == 0 and step < remaining:
                    manifest = save()
        except KeyboardInterrupt:
            save()  # Ctrl-C keeps the work: rerun
            raise
        elapsed = time.perf_counter() - start
        manifest = save()
    plot_learning_curves(out, k)
    for env in members.envs:
        env.close()
    return TrainReport(
        out,
        manifest,
        int(learner.steps.min()),
        taken,
        taken * k / elapsed if taken else 0.0,
        list(manifest.uncovered),
        recent.mean_returns(),
        recent.success_rates(),
        spent,
        str(learner.actor.net.compute_dtype).removeprefix("torch."),
        torch.get_num_threads(),
    )


@dataclass
class _Members:
    """What the loop steps: one environment per member, the batched learner, the runner over both, and the
    exact-resume point (None: a fresh start, or a resume from the checkpoints alone)."""

    envs: list[TaskEnv]
    learner: EnsembleSAC
    runner: LockstepRunner
    point: ResumePoint | None


def _setup_learner(plan: TrainingPlan, k: int, steps: int, out: Path, cfg: SACConfig) -> _Members:
    """Build the members' environments and learner from the plan, and load what a resumed run continues."""
    from pacman_ros.sim.env import make_env  # the simulators load only when training actually starts

    seed = cfg.seed
    family, manifest, tasks = plan.family, plan.manifest, plan.tasks
    envs = [make_env(family, tasks[plan.member_tasks[j][0]], seed=seed * 1000 + j) for j in range(k)]
    space = cast(Box, envs[0].action_space)
    learner = EnsembleSAC(
        k,
        family.obs_dim,
        family.action_dim,
        np.stack([t.params for t in tasks]),
        space.low,
        space.high,
        cfg,
        capacity=steps,  # the whole run's transitions: a resumed run's buffer is then the straight run's
    )
    if manifest.uncovered:
        print(
            f"pacman-train: {len(manifest.uncovered)} training task(s) not covered by any member, not trained on: "
            f"{', '.join(manifest.uncovered)}",
            file=sys.stderr,
        )

    def assign(env: TaskEnv, i: int) -> None:
        env.set_task(tasks[i])

    runner = LockstepRunner(learner, envs, plan.member_tasks, assign, seed=seed * 1000 + plan.done)
    point: ResumePoint | None = None
    if plan.resumed and (out / RESUME_NAME).exists():
        point = load_resume(out / RESUME_NAME, learner, runner)
    elif plan.resumed:
        for j, m in enumerate(manifest.members):
            learner.load_member(j, checkpoint_path(out, m), family.name)
    return _Members(envs, learner, runner, point)
