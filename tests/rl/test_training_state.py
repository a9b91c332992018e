"""The member file holds what a node runs; the critics fine-tuning needs live in a training-state file beside it.

Old member files that still hold their critics load everywhere, and pacman_ros.tools.split_members splits them.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.numpy import save as st_save

from harness.tiny_committee import build_committee
from pacman_ros.committee.directory import checkpoint_path, sha256_file, training_state_path
from pacman_ros.committee.manifest import load_manifest, write_manifest
from pacman_ros.policy.checkpoint import (
    CheckpointError,
    CheckpointMeta,
    content_sha256,
    read_checkpoint,
    read_training_tensors,
    save_member_files,
    save_policy,
    training_shapes,
)
from pacman_ros.policy.inference import load_policy
from pacman_ros.rl.ensemble_checkpoint import member_tensors
from pacman_ros.rl.networks import EnsembleActor, EnsembleTwinCritic
from pacman_ros.tools.split_members import main as split_main

HIDDEN = (8, 8)
META = CheckpointMeta("toy", 3, 2, 1, HIDDEN, 7, (0.0,) * 3, (1.0,) * 3, (0.0,), (1.0,), (-1.0, -1.0), (1.0, 1.0))


def _full_member() -> dict[str, np.ndarray]:
    """Member 0 of a tiny ensemble, actor and training state."""
    torch.manual_seed(0)
    actor = EnsembleActor(1, 4, 2, HIDDEN, torch.tensor([-1.0, -1.0]), torch.tensor([1.0, 1.0]))
    critic, target = EnsembleTwinCritic(1, 6, HIDDEN), EnsembleTwinCritic(1, 6, HIDDEN)
    return member_tensors(actor, 0, critic, target, torch.zeros(1))


def _old_layout(path: Path, member: CheckpointMeta, tensors: dict[str, np.ndarray]) -> Path:
    """A member file as written before the split: the train.* tensors inside it."""
    meta = member.to_dict()
    header = {"format": "pacman-policy/2", "meta": meta, "sha256": content_sha256(meta, tensors)}
    path.write_bytes(st_save(tensors, metadata={"pacman_checkpoint": json.dumps(header)}))
    return path


def test_the_member_file_holds_the_actor_and_the_state_file_the_rest(tmp_path: Path) -> None:
    full = _full_member()
    path = save_member_files(tmp_path / "member_0.safetensors", META, full)
    state = training_state_path(path)
    assert state.name == "member_0.training.safetensors" and state.exists()
    _, actor, _ = read_checkpoint(path)
    assert actor and not any(n.startswith("train.") for n in actor)
    _, both, _ = read_training_tensors(path)
    assert set(both) == set(full) and all(np.array_equal(both[n], full[n]) for n in full)
    with pytest.raises(CheckpointError, match="training-state file"):
        save_policy(tmp_path / "x.safetensors", META, full)
    # an actor-only save drops a stale state, which would describe other weights
    save_member_files(path, META, actor)
    assert not state.exists() and set(read_training_tensors(path)[1]) == set(actor)


def test_a_state_of_another_member_version_or_damaged_is_refused(tmp_path: Path) -> None:
    full = _full_member()
    path = save_member_files(tmp_path / "m.safetensors", META, full)
    state = training_state_path(path)
    kept = state.read_bytes()
    save_member_files(path, replace(META, steps=8), full)
    state.write_bytes(kept)  # the state of the member at 7 steps beside the member at 8
    with pytest.raises(CheckpointError, match="another version"):
        read_training_tensors(path)
    save_member_files(path, META, full)
    data = state.read_bytes()
    state.write_bytes(data[:-16] + bytes(b ^ 0xFF for b in data[-16:]))
    with pytest.raises(CheckpointError, match="corrupt"):
        read_training_tensors(path)
    state.write_bytes(b"")
    with pytest.raises(CheckpointError, match="empty"):
        read_training_tensors(path)
    load_policy(path)  # a node never reads the state: the member still loads


def test_old_member_files_load_and_split_into_the_same_numbers(tmp_path: Path) -> None:
    committee = build_committee(tmp_path / "committee")
    manifest = load_manifest(committee)
    obs = np.random.default_rng(0).normal(size=(4, 17))
    acts = []
    for m in manifest.members:  # rewrite every member as the old layout: its critics inside the member file
        path = checkpoint_path(committee, m)
        meta, actor, _ = read_checkpoint(path)
        train = {n: np.full(shape, 0.25, np.float32) for n, shape in training_shapes(meta).items()}
        _old_layout(path, meta, actor | train)
        m.sha256 = sha256_file(path)
        acts.append(load_policy(path).act(obs, np.ones(1)))  # an old file loads as a node loads it
        assert set(read_training_tensors(path)[1]) == set(actor) | set(train)
    write_manifest(committee, manifest)
    assert split_main([str(committee)]) == 0
    split = load_manifest(committee)  # the hashes follow the rewritten files
    for m, act in zip(split.members, acts):
        path = checkpoint_path(committee, m)
        assert not any(n.startswith("train.") for n in read_checkpoint(path)[1])
        assert training_state_path(path).exists()
        assert read_training_tensors(path)[1]["train.log_alpha"][0] == 0.25
        np.testing.assert_array_equal(load_policy(path).act(obs, np.ones(1)), act)
    assert split_main([str(committee)]) == 0  # already split: nothing to do
    assert split_main([str(tmp_path / "nowhere")]) == 2
