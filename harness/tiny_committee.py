"""A three-member HalfCheetahVel committee of untrained (random-init) members, for the graph tests and bench/.

Members serve target velocities around 0.5, 1.5 and 2.5 m/s (epsilon 0.5, L-inf): every task in
[0, 3] is covered, so "not covered" needs a committee with gaps (``representatives`` and ``epsilon``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pacman_ros.committee.cover import evaluate_cover
from pacman_ros.committee.directory import sha256_file
from pacman_ros.committee.manifest import TaskEntry, manifest_from_cover, write_manifest
from pacman_ros.rl.ensemble_checkpoint import init_policy_checkpoint
from pacman_ros.sim.env import make_env
from pacman_ros.tasks.registry import get_family

FAMILY = "halfcheetah_vel"


def member_checkpoint(path: Path, seed: int, hidden: Sequence[int] = (256, 256), training_state: bool = False) -> Path:
    """A random-init HalfCheetahVel member at ``path`` (the env's dimensions and action bounds); ``training_state``
    adds random-init critics beside it, for a test that fine-tunes a member."""
    family = get_family(FAMILY)
    env = make_env(family)
    space = env.action_space
    path.parent.mkdir(parents=True, exist_ok=True)
    return init_policy_checkpoint(
        path,
        family=FAMILY,
        obs_dim=env.observation_space.shape[0],
        act_dim=space.shape[0],
        param_dim=family.param_dim,
        seed=seed,
        hidden=hidden,
        action_low=space.low.tolist(),
        action_high=space.high.tolist(),
        training_state=training_state,
    )


def build_committee(
    directory: Path,
    representatives: Sequence[float] = (0.5, 1.5, 2.5),
    epsilon: float = 0.5,
    seed: int = 0,
    hidden: Sequence[int] = (256, 256),
    training_state: bool = False,
) -> Path:
    """Write committee.yaml and one checkpoint per member into ``directory``; returns the directory. ``hidden``
    and ``training_state`` are member_checkpoint's."""
    family = get_family(FAMILY)
    tasks = [TaskEntry(task_id=t.task_id, params=t.params, split="train") for t in family.tasks("train")]
    params = np.stack([t.params for t in tasks])
    cover = evaluate_cover(params, np.asarray(representatives, dtype=np.float64).reshape(-1, 1), epsilon, "linf")
    manifest = manifest_from_cover(cover, FAMILY, tasks, method="manual", seed=seed)
    for member in manifest.members:
        relative = f"members/{member.name}.safetensors"
        member_checkpoint(directory / relative, seed + member.index, hidden, training_state)
        member.checkpoint = relative
        member.sha256 = sha256_file(directory / relative)
    write_manifest(directory, manifest)
    return directory
