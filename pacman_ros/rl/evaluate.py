"""Evaluate a committee: the member the selector picks against the best member (the paper's oracle).

For every task of a split, every member runs the same episodes (same reset seeds), so the oracle
is the best member per task and the selector's pick (the nearest representative, flagged when the
task lies outside every epsilon-ball) is scored on exactly the same footing. Few-shot: every
member tries the task for a few episodes, the best is kept and optionally fine-tuned on that task
alone; the report has its score before and after.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from pacman_ros.committee.directory import checkpoint_path
from pacman_ros.policy.checkpoint import CheckpointError, critic_layer_norm, read_training_tensors
from pacman_ros.policy.inference import Policy, load_committee_members, load_policy
from pacman_ros.rl.rollout import LockstepRunner
from pacman_ros.rl.sac import EnsembleSAC, SACConfig
from pacman_ros.rl.sac_config import finetune_learning_starts, run_config
from pacman_ros.tasks.family import Task, TaskFamily

EVAL_SEED_OFFSET = 10_000  # evaluation episodes reset with seed + offset + episode
FEW_SHOT_SEED_OFFSET = 20_000  # few-shot trial episodes use other initial states than the final evaluation


@dataclass(frozen=True)
class Score:
    """A member's result on one task over some episodes."""

    mean_return: float
    success_rate: float | None  # None for families without a success signal
    episodes: int
    mean_velocity: float | None = None  # m/s, mean over steps of the velocity the task commands; None without one

    def key(self) -> tuple[float, float]:
        """Ordering for 'best member': success rate first where the family has it, then return."""
        return (self.success_rate if self.success_rate is not None else 0.0, self.mean_return)


@dataclass(frozen=True)
class TaskEvaluation:
    task_id: str
    split: str
    covered: bool  # some representative within epsilon
    distance: float  # to the selected member's representative
    selected: int  # the member the selector picks (nearest representative)
    selected_score: Score
    oracle: int  # the best member on this task
    oracle_score: Score
    member_returns: list[float]


@dataclass(frozen=True)
class FewShotResult:
    task_id: str
    split: str
    chosen: int  # best member over the trial episodes
    trial_returns: list[float]  # every member's mean return over the trials
    before: Score  # the chosen member, evaluation episodes
    after: Score | None  # after fine-tuning (None without fine-tuning)
    finetune_steps: int


def run_episodes(policy: Policy, env, task: Task, episodes: int, seed: int) -> Score:
    """Deterministic episodes of one policy on one task; episode e resets with seed + e."""
    from pacman_ros.sim.env import TASK_VELOCITY

    env.set_task(task)
    returns, successes, velocities = [], [], []
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        policy.reset_state()  # a recurrent ONNX member starts each episode from zeros
        total, success, done = 0.0, False, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy.act(obs, task.params))
            total += float(reward)
            success |= bool(info["success"])
            if TASK_VELOCITY in info:
                velocities.append(float(info[TASK_VELOCITY]))
            done = terminated or truncated
        returns.append(total)
        successes.append(success)
    rate = float(np.mean(successes)) if env.family.has_success else None
    return Score(float(np.mean(returns)), rate, episodes, float(np.mean(velocities)) if velocities else None)


def select_tasks(family: TaskFamily, split: str, task_ids: Sequence[str] | None) -> list[Task]:
    """The tasks of a split, or the named ones (any the family knows, DescriptorError otherwise)."""
    return family.tasks(split) if task_ids is None else [family.get_task(t) for t in task_ids]


def _setup(
    directory: str | Path,
    split: str,
    task_ids: Sequence[str] | None,
    seed: int,
    on_start: Callable[[int], None] | None,
    training_state: bool = False,
):
    """The committee, its family, the member policies, the tasks to score and one env to score them in; then
    ``on_start`` with the number of tasks (a progress bar shown before a refusal would print on its line).
    ``training_state``: refuse a committee with a member that has none to fine-tune (only an ONNX file)."""
    from pacman_ros.sim.env import make_env

    manifest, family, policies = load_committee_members(directory)
    if training_state and (imported := [m.index for m in manifest.members if m.checkpoint is None]):
        raise CheckpointError(
            f"{directory}: member(s) {', '.join(map(str, imported))} have only an ONNX file: fine-tuning needs a "
            "checkpoint with its training state (use --few-shot without --finetune-steps)"
        )
    tasks = select_tasks(family, split, task_ids)
    if on_start is not None:
        on_start(len(tasks))
    return manifest, family, policies, tasks, make_env(family, tasks[0] if tasks else None, seed=seed)


def evaluate_committee(
    directory: str | Path,
    split: str = "test",
    episodes: int = 5,
    seed: int = 0,
    task_ids: Sequence[str] | None = None,
    on_task: Callable[[TaskEvaluation], None] | None = None,
    on_start: Callable[[int], None] | None = None,
) -> list[TaskEvaluation]:
    """Selector and oracle on every task of `split` (or of `task_ids`), covered or not; ``on_start`` hears the
    number of tasks once the committee and the tasks are validated."""
    manifest, family, policies, tasks, env = _setup(directory, split, task_ids, seed, on_start)
    results = []
    for task in tasks:
        scores = [run_episodes(p, env, task, episodes, seed + EVAL_SEED_OFFSET) for p in policies]
        sel = manifest.select(task.params)
        best = max(range(len(scores)), key=lambda j: scores[j].key())
        result = TaskEvaluation(
            task.task_id,
            family.split_of(task.task_id),
            sel.covered,
            float(sel.distance),
            sel.member,
            scores[sel.member],
            best,
            scores[best],
            [s.mean_return for s in scores],
        )
        results.append(result)
        if on_task is not None:
            on_task(result)
    env.close()
    return results


def few_shot(
    directory: str | Path,
    split: str = "test",
    shots: int = 3,
    finetune_steps: int = 0,
    episodes: int = 5,
    seed: int = 0,
    config: SACConfig | None = None,
    task_ids: Sequence[str] | None = None,
    on_task: Callable[[FewShotResult], None] | None = None,
    on_start: Callable[[int], None] | None = None,
) -> list[FewShotResult]:
    """Per task: try every member for `shots` episodes, keep the best, optionally fine-tune it, score before/after
    (``on_start``: as for evaluate_committee)."""
    manifest, family, policies, tasks, env = _setup(
        directory, split, task_ids, seed, on_start, training_state=finetune_steps > 0
    )
    results = []
    for task in tasks:
        trials = [run_episodes(p, env, task, shots, seed + FEW_SHOT_SEED_OFFSET) for p in policies]
        chosen = max(range(len(trials)), key=lambda j: trials[j].key())
        before = run_episodes(policies[chosen], env, task, episodes, seed + EVAL_SEED_OFFSET)
        after = None
        if finetune_steps:
            tuned = finetune(
                checkpoint_path(directory, manifest.members[chosen]),
                family,
                task,
                finetune_steps,
                seed,
                config,
            )
            after = run_episodes(tuned, env, task, episodes, seed + EVAL_SEED_OFFSET)
        result = FewShotResult(
            task.task_id,
            family.split_of(task.task_id),
            chosen,
            [t.mean_return for t in trials],
            before,
            after,
            finetune_steps,
        )
        results.append(result)
        if on_task is not None:
            on_task(result)
    env.close()
    return results


def finetune(
    path: Path, family: TaskFamily, task: Task, steps: int, seed: int, config: SACConfig | None = None
) -> Policy:
    """A copy of one member trained `steps` more env steps on `task` alone (the checkpoint is not changed)."""
    runner = finetune_runner(path, family, task, steps, seed, config)
    runner.run(steps)
    runner.envs[0].close()
    with tempfile.TemporaryDirectory() as tmp:
        return load_policy(
            runner.learner.save_member(0, Path(tmp) / "finetuned.safetensors", family.name, training_state=False)
        )


def finetune_runner(
    path: Path,
    family: TaskFamily,
    task: Task,
    steps: int,
    seed: int,
    config: SACConfig | None = None,
    reset_seed: int | None = None,
) -> LockstepRunner:
    """A one-member learner resumed from the member at ``path`` (its checkpoint and training state: critics,
    targets, temperature), in an env of ``task`` alone, with room for ``steps`` transitions: fine-tuning for the
    few-shot evaluation and for growing a committee (rl/grow.py). Episodes reset from ``reset_seed`` (default
    ``seed``); the runner's one env is the caller's to close."""
    from pacman_ros.sim.env import make_env

    meta, tensors, _ = read_training_tensors(path)
    cfg = replace(  # the member's own architecture: its hidden widths and whether its critics are normalised
        run_config(config, seed, learning_starts=finetune_learning_starts(steps)),
        hidden=meta.hidden,
        critic_layer_norm=critic_layer_norm(tensors),
    )
    env = make_env(family, task, seed=seed + FEW_SHOT_SEED_OFFSET)
    learner = EnsembleSAC(
        1,
        meta.obs_dim,
        meta.act_dim,
        task.params.reshape(1, -1),
        np.array(meta.action_low),
        np.array(meta.action_high),
        cfg,
        capacity=steps,
        param_stats=(np.array(meta.param_mean), np.array(meta.param_std)),
    )
    learner.load_member(0, path, family.name)
    return LockstepRunner(
        learner, [env], [[0]], lambda e, i: e.set_task(task), seed=seed if reset_seed is None else reset_seed
    )


def summarize(results: list[TaskEvaluation]) -> dict:
    """Means over tasks: selector vs oracle, overall and on covered tasks."""

    def mean(xs: Sequence[float]) -> float | None:
        return float(np.mean(xs)) if xs else None

    covered = [r for r in results if r.covered]
    out = {
        "tasks": len(results),
        "covered": len(covered),
        "selector_return": mean([r.selected_score.mean_return for r in results]),
        "oracle_return": mean([r.oracle_score.mean_return for r in results]),
        "selector_return_covered": mean([r.selected_score.mean_return for r in covered]),
        "selector_is_oracle": mean([float(r.selected == r.oracle) for r in results]),
    }
    if results and results[0].selected_score.mean_velocity is not None:
        out["selector_velocity"] = mean([v for r in results if (v := r.selected_score.mean_velocity) is not None])
    if results and results[0].selected_score.success_rate is not None:
        out["selector_success"] = mean([s for r in results if (s := r.selected_score.success_rate) is not None])
        out["oracle_success"] = mean([s for r in results if (s := r.oracle_score.success_rate) is not None])
    return out


def as_json(result: TaskEvaluation | FewShotResult) -> dict:
    return asdict(result)
