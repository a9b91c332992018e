"""Growing a committee for a task outside its cover: fine-tune a copy of the nearest member, resumably, then gate it.

The candidate starts from the nearest member's checkpoint and training state (evaluate.finetune_runner) and
trains in the grow request's staging folder (committee/growth.py) in chunks. After each chunk the candidate,
checkpoint and training state, goes under a new name, then progress.json, written atomically, names it and the
older chunk is deleted: a worker killed at any moment leaves one whole chunk to resume from. The replay buffer
is not kept (it would be most of the bytes, for a few minutes of steps): a resumed run refills it with the
candidate's own policy before it updates again, as a member resumed from its checkpoint does.

The gate scores the candidate and the incumbent (the member serving the task now) on the same recorded episode
seeds; the candidate joins the committee only with a mean return above the incumbent's plus a margin.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from pacman_ros.committee.directory import atomic_write, training_state_path
from pacman_ros.committee.growth import GrowthError
from pacman_ros.policy.inference import load_member
from pacman_ros.rl.evaluate import EVAL_SEED_OFFSET, finetune_runner, run_episodes
from pacman_ros.rl.sac_config import SACConfig, finetune_learning_starts
from pacman_ros.tasks.family import Task, TaskFamily

PROGRESS_NAME = "progress.json"
DEFAULT_SAVE_EVERY = 1000  # env steps between saved chunks at most: what a kill can cost


@dataclass(frozen=True)
class Progress:
    """What progress.json holds: the grow request's settings, and how far its candidate has trained."""

    steps: int  # env steps done
    total: int  # env steps asked for
    seed: int
    grown_from: int  # the member the candidate started from
    params: list[float]  # the task's
    checkpoint: str | None  # the candidate after ``steps``, a file of the staging folder; None before a chunk


@dataclass(frozen=True)
class GateResult:
    """The candidate against the incumbent on the same episodes."""

    candidate: float  # mean return
    incumbent: float
    margin: float
    seeds: list[int]  # episode e of both reset with seeds[e]
    passed: bool  # candidate > incumbent + margin


def start_progress(staging: Path, grown_from: int, task: Task, total: int, seed: int) -> Progress:
    """Where a grow request stands: its saved progress when an earlier run of it saved a chunk, else step 0.

    GrowthError when the staging folder holds another request's run (other steps, seed, member or task): a
    resume must continue the same fine-tuning."""
    fresh = Progress(0, total, seed, grown_from, task.params.tolist(), None)
    path = staging / PROGRESS_NAME
    if not path.is_file():
        return fresh
    try:
        saved = Progress(**json.loads(path.read_text()))
    except (OSError, ValueError, TypeError) as err:
        raise GrowthError(f"{path}: not a progress file of a grow request ({err})") from None
    if replace(saved, steps=0, checkpoint=None) != fresh:
        raise GrowthError(
            f"{path}: saved by a run with other settings (steps {saved.total}, seed {saved.seed}, member "
            f"{saved.grown_from}, params {saved.params}); use another request id"
        )
    return saved


def grow_candidate(
    member: Path,
    family: TaskFamily,
    task: Task,
    staging: Path,
    progress: Progress,
    save_every: int | None = None,
    threads: int = 0,
    on_progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Fine-tune ``member`` (the nearest member's checkpoint) on ``task`` from ``progress`` up to its total,
    saving every ``save_every`` steps (default: a fifth of the total, at most DEFAULT_SAVE_EVERY) and telling
    ``on_progress(steps_done, steps_total)``; returns the staged candidate's checkpoint."""
    done, total = progress.steps, progress.total
    if done >= total and progress.checkpoint is not None:
        return staging / progress.checkpoint
    chunk = save_every or min(DEFAULT_SAVE_EVERY, max(total // 5, 1))
    source = member if progress.checkpoint is None else staging / progress.checkpoint
    config = SACConfig(seed=progress.seed, threads=threads, learning_starts=finetune_learning_starts(total - done))
    runner = finetune_runner(source, family, task, total - done, progress.seed, config, reset_seed=progress.seed + done)
    staging.mkdir(parents=True, exist_ok=True)
    try:
        while done < total:
            runner.run(min(chunk, total - done))
            done = min(done + chunk, total)
            name = f"candidate_{done}.safetensors"
            runner.learner.save_member(0, staging / name, family.name)
            older, progress = progress.checkpoint, replace(progress, steps=done, checkpoint=name)
            atomic_write(staging / PROGRESS_NAME, json.dumps(asdict(progress)).encode())
            if older is not None and older != name:
                (staging / older).unlink(missing_ok=True)
                training_state_path(staging / older).unlink(missing_ok=True)
            if on_progress is not None:
                on_progress(done, total)
    finally:
        runner.envs[0].close()
    assert progress.checkpoint is not None  # total >= 1: at least one chunk was saved
    return staging / progress.checkpoint


def gate(
    candidate: Path, incumbent: Path, family: TaskFamily, task: Task, episodes: int, seed: int, margin: float
) -> GateResult:
    """Both members' mean return on ``task`` over the same ``episodes`` (seeds from seed + EVAL_SEED_OFFSET, as
    pacman-eval's), each checkpoint validated against the family; passed: candidate > incumbent + margin."""
    from pacman_ros.sim.env import make_env

    start = seed + EVAL_SEED_OFFSET
    env = make_env(family, task, seed=start)
    try:
        cand, inc = (
            run_episodes(load_member(p, family), env, task, episodes, start).mean_return for p in (candidate, incumbent)
        )
    finally:
        env.close()
    return GateResult(cand, inc, margin, list(range(start, start + episodes)), cand > inc + margin)
