"""Exact resume: N steps straight and N/2 + resume + N/2 give bit-identical members (CPU float32)."""

from __future__ import annotations

from pathlib import Path

import torch

from pacman_ros.committee.directory import RESUME_NAME, checkpoint_path
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.rl.resume import read_resume
from pacman_ros.rl.sac import SACConfig
from pacman_ros.rl.trainer import train_committee

STEPS = 260  # per member: the half (130) ends mid-episode (episodes are 200 steps) and after learning_starts
CONFIG = SACConfig(hidden=(32, 32), batch_size=32, learning_starts=60, matmul_dtype="float32", threads=1)


def _train(out: Path, steps: int) -> None:
    train_committee("halfcheetah_vel", 2, 0.8, "gia", steps, out, config=CONFIG, progress=False, save_every=50)


def test_half_resume_half_is_bit_identical_to_straight(tmp_path: Path) -> None:
    straight, halves = tmp_path / "straight", tmp_path / "halves"
    _train(straight, STEPS)
    _train(halves, STEPS // 2)
    _train(halves, STEPS)
    for m in load_manifest(straight).members:  # checkpoint bytes equal: actor, critics, targets, temperature
        assert checkpoint_path(straight, m).read_bytes() == checkpoint_path(halves, m).read_bytes()
    (doc_a, a), (doc_b, b) = read_resume(straight / RESUME_NAME), read_resume(halves / RESUME_NAME)
    assert a.keys() == b.keys() and any(name.startswith("opt.critic") for name in a)
    for name in a:  # optimiser moments, replay buffers, RNG states, env states
        assert torch.equal(a[name], b[name]), name
    assert doc_a == doc_b
    assert (straight / "training_log.csv").read_text().count("\n") == (halves / "training_log.csv").read_text().count(
        "\n"
    )
