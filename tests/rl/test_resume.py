"""Exact resume: N steps straight and N/2 + resume + N/2 give bit-identical members (CPU float32)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from pacman_ros.committee.directory import RESUME_NAME, checkpoint_path
from pacman_ros.committee.manifest import ManifestError, load_manifest
from pacman_ros.rl.sac import SACConfig
from pacman_ros.rl.trainer import train_committee
from tests.support.resume_check import assert_halves_match

STEPS = 260  # per member: the half (130) ends mid-episode (episodes are 200 steps) and after learning_starts
CONFIG = SACConfig(hidden=(32, 32), batch_size=32, learning_starts=60, matmul_dtype="float32", threads=1)


def _train(out: Path, steps: int) -> None:
    train_committee("halfcheetah_vel", 2, 0.8, "gia", steps, out, config=CONFIG, progress=False, save_every=50)


@pytest.fixture(scope="module")
def straight(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A committee trained STEPS straight through: what every resumed run must equal (read only)."""
    out = tmp_path_factory.mktemp("straight") / "committee"
    _train(out, STEPS)
    return out


@pytest.fixture(scope="module")
def half_trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A committee trained to STEPS // 2, with its resume state (tests copy it before changing it)."""
    out = tmp_path_factory.mktemp("half") / "committee"
    _train(out, STEPS // 2)
    return out


def test_half_resume_half_is_bit_identical_to_straight(straight: Path, tmp_path: Path) -> None:
    halves = tmp_path / "halves"
    _, tensors = assert_halves_match(_train, straight, halves, STEPS)
    assert any(name.startswith("opt.critic") for name in tensors)
    assert (straight / "training_log.csv").read_text().count("\n") == (halves / "training_log.csv").read_text().count(
        "\n"
    )


def test_a_run_killed_between_rewriting_two_members_resumes_bit_identical(
    straight: Path, half_trained: Path, tmp_path: Path
) -> None:
    """A kill while member files are rewritten leaves one file newer than the manifest's sha256; the resume
    state holds every member, so the run resumes from it and rewrites them all."""
    halves = shutil.copytree(half_trained, tmp_path / "halves")
    first, second = (checkpoint_path(halves, m) for m in load_manifest(halves).members)
    first.write_bytes(second.read_bytes())  # a valid checkpoint the manifest's sha256 does not name
    with pytest.raises(ManifestError, match="sha256"):
        load_manifest(halves)
    _train(halves, STEPS)
    for m in load_manifest(halves).members:
        assert checkpoint_path(straight, m).read_bytes() == checkpoint_path(halves, m).read_bytes()


def test_without_a_resume_state_a_changed_member_file_is_refused(half_trained: Path, tmp_path: Path) -> None:
    out = shutil.copytree(half_trained, tmp_path / "committee")
    (out / RESUME_NAME).unlink()
    first, second = (checkpoint_path(out, m) for m in load_manifest(out).members)
    first.write_bytes(second.read_bytes())
    manifest_before = (out / "committee.yaml").read_bytes()
    with pytest.raises(ManifestError, match="sha256"):
        _train(out, STEPS)
    assert (out / "committee.yaml").read_bytes() == manifest_before


def test_meta_world_half_resume_half_is_bit_identical_to_straight(tmp_path: Path) -> None:
    """Meta-World keeps part of its episode in Python: a resume mid-episode rebuilds it (sim/metaworld_mt50.py)."""
    straight, halves = tmp_path / "straight", tmp_path / "halves"
    tasks = ["reach-v3", "push-v3", "drawer-close-v3"]
    steps = 140  # per member: the half (70) ends mid-episode (episodes are 500 steps) and after learning_starts

    def train(out: Path, n: int) -> None:
        train_committee(
            "metaworld_mt50", 2, 0.8, "gea", n, out, config=CONFIG, progress=False, save_every=35, task_ids=tasks
        )

    train(straight, steps)
    doc, _ = assert_halves_match(train, straight, halves, steps)
    assert all("metaworld" in env for env in doc["envs"])
