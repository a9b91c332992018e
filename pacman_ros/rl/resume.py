"""Exact resume: the whole state of a training run in one safetensors file, with its scalars as JSON.

A member checkpoint holds what a deployed member and a warm restart need (weights, critics,
temperature, normalisation). Continuing a run *exactly* needs everything else the next step reads:
every member's replay buffer, both Adam optimisers' moments and step counts, the torch and numpy RNG
states, the step counters, the rollout's running episodes (observations, returns, whose turn) and each
environment's MuJoCo state. With all of it, N steps straight and N/2 + resume + N/2 give bit-identical
weights (CPU float32, same thread count; tests/rl/test_resume.py).

Nothing here is pickled: tensors go to safetensors (torch RNG states as uint8 tensors), everything
else to one JSON object in the header's metadata (numpy RNG state via bit_generator.state). One file,
written atomically, so a reader sees one consistent state or the previous one.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors.torch import load as st_load
from safetensors.torch import save as st_save

from pacman_ros.committee.directory import atomic_write
from pacman_ros.policy.checkpoint import MAX_HEADER_BYTES  # safetensors' own limit on the JSON header
from pacman_ros.rl.rollout import LockstepRunner
from pacman_ros.rl.sac import EnsembleSAC

RESUME_FORMAT = "pacman-resume/1"
METADATA_KEY = "pacman_resume"
# SACConfig fields that do not change what a step computes, so a resume may change them.
FREE_CONFIG_FIELDS = ("device", "threads", "buffer_size")


class ResumeError(ValueError):
    """A resume file that is not one, or was written by a run with other settings."""


@dataclass(frozen=True)
class ResumePoint:
    """Where a loaded state continues."""

    steps: int  # env steps per member already taken
    log_bytes: int  # length of training_log.csv when the state was saved (later rows are a lost future)


def _config_doc(learner: EnsembleSAC) -> dict[str, Any]:
    doc = asdict(learner.config)
    for name in FREE_CONFIG_FIELDS:
        doc.pop(name)
    doc["hidden"] = list(doc["hidden"])
    return doc


def _optimiser_tensors(opt: torch.optim.Optimizer, prefix: str, out: dict[str, torch.Tensor]) -> None:
    for index, state in opt.state_dict()["state"].items():
        for key, value in state.items():
            out[f"{prefix}.{index}.{key}"] = torch.as_tensor(value)


def _load_optimiser(opt: torch.optim.Optimizer, prefix: str, tensors: dict[str, torch.Tensor]) -> None:
    state: dict[int, dict[str, torch.Tensor]] = {}
    for name, value in tensors.items():
        if name.startswith(prefix + "."):
            index, key = name[len(prefix) + 1 :].split(".", 1)
            state.setdefault(int(index), {})[key] = value
    doc = opt.state_dict()
    doc["state"] = state
    opt.load_state_dict(doc)


def save_resume(path: Path, learner: EnsembleSAC, runner: LockstepRunner, log_bytes: int) -> Path:
    """Write the learner's, the rollout's and the environments' state to ``path`` (atomically)."""
    replay = learner.replay
    tensors: dict[str, torch.Tensor] = {}
    for name, module in (("actor", learner.actor), ("critic", learner.critic), ("target", learner.target)):
        for key, value in module.state_dict().items():
            tensors[f"{name}.{key}"] = value
    tensors["log_alpha"] = learner.log_alpha.detach()
    tensors["obs_mean"], tensors["obs_std"] = learner.obs_mean, learner.obs_std
    _optimiser_tensors(learner.critic_opt, "opt.critic", tensors)
    _optimiser_tensors(learner.actor_opt, "opt.actor", tensors)
    tensors["replay"] = replay.data[:, : replay.size]
    tensors["rng.torch"] = torch.get_rng_state()
    tensors["rng.generator"] = learner.generator.get_state()
    if learner.device.type == "cuda":
        tensors["rng.cuda"] = torch.cuda.get_rng_state(learner.device)
    tensors["runner.obs"] = torch.from_numpy(runner.obs.copy())
    envs = []
    for k, env in enumerate(runner.envs):
        fields, state = env.snapshot()
        tensors[f"env.{k}"] = torch.from_numpy(state)
        envs.append(fields)
    doc = {
        "format": RESUME_FORMAT,
        "config": _config_doc(learner),
        "k": learner.k,
        "obs_dim": learner.obs_dim,
        "act_dim": learner.act_dim,
        "param_dim": learner.param_dim,
        "steps": learner.steps.tolist(),
        "updates": learner.updates,
        "policy_ready": learner.policy_ready,
        "normalisation_frozen": learner.normalisation_frozen,
        "replay": {"pos": replay.pos, "size": replay.size, "capacity": replay.capacity},
        "rng_numpy": learner.rng.bit_generator.state,
        "runner": runner.state(),
        "envs": envs,
        "log_bytes": log_bytes,
    }
    cpu = {name: t.detach().to("cpu").contiguous() for name, t in tensors.items()}
    data = st_save(cpu, metadata={METADATA_KEY: json.dumps(doc, sort_keys=True, allow_nan=False)})
    atomic_write(path, data)
    return path


def read_resume(path: Path) -> tuple[dict[str, Any], dict[str, torch.Tensor]]:
    """Parse a resume file: (the JSON document, the tensors); ResumeError if it is not one."""
    try:
        data = path.read_bytes()
        tensors = st_load(data)
    except OSError as err:
        raise ResumeError(f"{path}: not a readable resume file ({err})") from None
    except Exception as err:  # safetensors raises its own error type on damaged data
        raise ResumeError(f"{path}: damaged resume file ({err})") from None
    return _document(path, data[8 : 8 + int.from_bytes(data[:8], "little")]), tensors


def read_resume_doc(path: Path) -> dict[str, Any]:
    """The JSON document of a resume file from its header alone: the steps taken, without reading the replay
    buffers behind it (hundreds of MB on a long run); ResumeError if it is not one."""
    try:
        with open(path, "rb") as f:
            n = int.from_bytes(f.read(8), "little")
            if not 0 < n <= MAX_HEADER_BYTES:
                raise ValueError(f"header length {n}")
            header = f.read(n)
    except (OSError, ValueError) as err:
        raise ResumeError(f"{path}: not a readable resume file ({err})") from None
    return _document(path, header)


def _document(path: Path, header: bytes) -> dict[str, Any]:
    """The resume document inside a safetensors header (its JSON bytes)."""
    try:
        doc = json.loads(json.loads(header)["__metadata__"][METADATA_KEY])
    except (ValueError, KeyError, TypeError) as err:  # json.JSONDecodeError and UnicodeDecodeError are ValueErrors
        raise ResumeError(f"{path}: not a readable resume file ({err})") from None
    if not isinstance(doc, dict) or doc.get("format") != RESUME_FORMAT:
        raise ResumeError(f"{path}: not a resume file of format {RESUME_FORMAT!r}")
    return doc


def load_resume(path: Path, learner: EnsembleSAC, runner: LockstepRunner) -> ResumePoint:
    """Put the state saved in ``path`` back into a freshly built learner, its rollout and its envs."""
    doc, tensors = read_resume(path)
    wanted = {"config": _config_doc(learner), "k": learner.k, "obs_dim": learner.obs_dim}
    wanted |= {"act_dim": learner.act_dim, "param_dim": learner.param_dim}
    for option in ("critic_layer_norm", "project_params"):  # resume files from before an option had none
        doc["config"].setdefault(option, False)
    for field, value in wanted.items():
        if doc[field] != value:
            raise ResumeError(f"{path}: field '{field}' is {doc[field]!r}; this run has {value!r}")
    dev = learner.device
    tensors = {name: t.to(dev) if not name.startswith("rng.") else t for name, t in tensors.items()}
    with torch.no_grad():
        for name, module in (("actor", learner.actor), ("critic", learner.critic), ("target", learner.target)):
            module.load_state_dict(
                {key[len(name) + 1 :]: t for key, t in tensors.items() if key.startswith(name + ".")}
            )
        learner.log_alpha.copy_(tensors["log_alpha"])
        learner.obs_mean.copy_(tensors["obs_mean"])
        learner.obs_std.copy_(tensors["obs_std"])
    _load_optimiser(learner.critic_opt, "opt.critic", tensors)
    _load_optimiser(learner.actor_opt, "opt.actor", tensors)
    _load_replay(learner, doc["replay"], tensors["replay"], path)
    torch.set_rng_state(tensors["rng.torch"])
    learner.generator.set_state(tensors["rng.generator"])
    if "rng.cuda" in tensors and dev.type == "cuda":
        torch.cuda.set_rng_state(tensors["rng.cuda"], dev)
    learner.rng.bit_generator.state = doc["rng_numpy"]
    learner.steps = np.asarray(doc["steps"], dtype=np.int64)
    learner.updates = int(doc["updates"])
    learner.policy_ready = bool(doc["policy_ready"])
    learner.normalisation_frozen = bool(doc["normalisation_frozen"])
    runner.restore(doc["runner"], tensors["runner.obs"].cpu().numpy())
    for k, env in enumerate(runner.envs):
        env.restore(doc["envs"][k], tensors[f"env.{k}"].cpu().numpy())
    return ResumePoint(int(min(doc["steps"])), int(doc["log_bytes"]))


def _load_replay(learner: EnsembleSAC, meta: dict[str, int], rows: torch.Tensor, path: Path) -> None:
    """The saved rows into this run's buffer: as saved when the capacity is the same, else (a run asked
    for more steps than the saved one) in order at the front, which needs a buffer that had not wrapped."""
    replay = learner.replay
    size, pos, capacity = meta["size"], meta["pos"], meta["capacity"]
    wrapped = size == capacity and pos != 0
    if capacity != replay.capacity and (wrapped or size > replay.capacity):
        raise ResumeError(
            f"{path}: its replay buffers (capacity {capacity}, wrapped) do not fit this run's ({replay.capacity})"
        )
    replay.data[:, :size].copy_(rows)
    replay.size = size
    replay.pos = pos if capacity == replay.capacity else size % replay.capacity
