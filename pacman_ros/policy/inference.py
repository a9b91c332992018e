"""The inference side of a member: deterministic actions from a validated checkpoint, in numpy.

A policy node loads one member through ``load_member``; evaluation loads a whole committee through
``load_committee_members`` (an imported member that has only an ONNX file through onnx_member.py). Both
check the checkpoint against the family's declared sizes, so nothing builds a simulator to learn them, and
neither needs torch.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from pacman_ros.committee.directory import checkpoint_path
from pacman_ros.committee.manifest import Manifest, load_manifest
from pacman_ros.policy.checkpoint import CheckpointError, CheckpointMeta, read_checkpoint
from pacman_ros.tasks.family import TaskFamily
from pacman_ros.tasks.registry import get_family

if TYPE_CHECKING:
    from pacman_ros.policy.onnx_member import OnnxPolicy


class Sizes(Protocol):
    """What a backend's inputs are checked against: a checkpoint's meta or an ONNX member's contract."""

    @property
    def obs_dim(self) -> int: ...

    @property
    def param_dim(self) -> int: ...


def batch_inputs(meta: Sizes, obs: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Check one or n (observation, task parameters) pairs against ``meta``: float64 arrays (n, obs_dim) and
    (n, param_dim), and whether a single pair was given. Every backend refuses the same inputs (ValueError)."""
    obs = np.asarray(obs, dtype=np.float64)
    params = np.asarray(params, dtype=np.float64)
    if obs.ndim not in (1, 2) or obs.shape[-1] != meta.obs_dim:
        raise ValueError(f"observation must have shape ({meta.obs_dim},) or (n, {meta.obs_dim}), got {obs.shape}")
    if params.ndim not in (1, 2) or params.shape[-1] != meta.param_dim:
        raise ValueError(
            f"task params must have shape ({meta.param_dim},) or (n, {meta.param_dim}), got {params.shape}"
        )
    if not (np.isfinite(obs).all() and np.isfinite(params).all()):
        raise ValueError("observation and task params must be finite")
    single = obs.ndim == 1 and params.ndim == 1
    obs2, params2 = np.atleast_2d(obs), np.atleast_2d(params)
    if obs2.shape[0] != params2.shape[0] and 1 not in (obs2.shape[0], params2.shape[0]):
        raise ValueError(f"batch sizes differ: {obs2.shape[0]} observations, {params2.shape[0]} param vectors")
    n = max(obs2.shape[0], params2.shape[0])
    return np.broadcast_to(obs2, (n, meta.obs_dim)), np.broadcast_to(params2, (n, meta.param_dim)), single


class Policy:
    """One committee member for inference: deterministic action = tanh(mean), scaled to the bounds.

    Pure numpy in float64, so a ROS node runs it without torch threads and gets the same action
    for the same input every time.
    """

    def __init__(self, meta: CheckpointMeta, tensors: Mapping[str, np.ndarray], sha256: str) -> None:
        self.meta = meta
        self.sha256 = sha256
        f64 = {n: np.asarray(t, dtype=np.float64) for n, t in tensors.items()}
        self._hidden = [
            (f64[f"actor.hidden.{i}.weight"], f64[f"actor.hidden.{i}.bias"]) for i in range(len(meta.hidden))
        ]
        self._mean = (f64["actor.mean.weight"], f64["actor.mean.bias"])
        self._obs_mean, self._obs_std = np.array(meta.obs_mean), np.array(meta.obs_std)
        self._param_mean, self._param_std = np.array(meta.param_mean), np.array(meta.param_std)
        low, high = np.array(meta.action_low), np.array(meta.action_high)
        self._scale, self._bias = (high - low) / 2, (high + low) / 2

    def act(self, obs: np.ndarray, params: np.ndarray) -> np.ndarray:
        """obs (obs_dim,) or (n, obs_dim); params (param_dim,) or (n, param_dim) -> action(s), float64."""
        obs2, params2, single = batch_inputs(self.meta, obs, params)
        x = np.concatenate([(obs2 - self._obs_mean) / self._obs_std, (params2 - self._param_mean) / self._param_std], 1)
        for w, b in self._hidden:
            x = np.maximum(x @ w + b, 0.0)
        action = np.tanh(x @ self._mean[0] + self._mean[1]) * self._scale + self._bias
        return action[0] if single else action

    def reset_state(self) -> None:
        """Nothing to reset: a feed-forward member (OnnxPolicy carries the state of a recurrent one)."""


def load_policy(
    path: str | Path,
    *,
    family: str | None = None,
    obs_dim: int | None = None,
    act_dim: int | None = None,
    param_dim: int | None = None,
) -> Policy:
    """Load and validate one member; CheckpointError says what is wrong and nothing is returned."""
    meta, tensors, sha = read_checkpoint(path, family=family, obs_dim=obs_dim, act_dim=act_dim, param_dim=param_dim)
    return Policy(meta, tensors, sha)


def load_member(path: str | Path, family: TaskFamily) -> Policy:
    """A member checkpoint validated against ``family`` (its name and declared sizes)."""
    return load_policy(
        path, family=family.name, obs_dim=family.obs_dim, act_dim=family.action_dim, param_dim=family.param_dim
    )


def load_committee_members(directory: str | Path) -> tuple[Manifest, TaskFamily, list[Policy | OnnxPolicy]]:
    """The manifest, its family and every member's policy, each validated against the family: the checkpoint
    where the manifest names one, else the member's ONNX file (an imported member, pacman-import)."""
    manifest = load_manifest(directory)
    family = get_family(manifest.family)
    policies: list[Policy | OnnxPolicy] = []
    for m in manifest.members:
        if m.checkpoint is not None:
            policies.append(load_member(checkpoint_path(directory, m), family))
        elif m.onnx is not None:
            from pacman_ros.policy.onnx_member import load_listed_onnx  # onnx costs 0.5 s to import: only here

            policies.append(load_listed_onnx(directory, m, family))
        else:
            raise CheckpointError(f"{directory}: member {m.index} has no checkpoint (is the committee trained?)")
    return manifest, family, policies
