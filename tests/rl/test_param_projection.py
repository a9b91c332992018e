"""Projected task parameters (SACConfig.project_params): the basis spans the training tasks, a checkpoint keeps
the full input and acts as the learner does, it loads back into either kind of learner, training resumes
bit-identically, and the option travels through a spec."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from pacman_ros.experiments.spec import SpecError, parse_spec
from pacman_ros.experiments.trial import _sac_config
from pacman_ros.policy.checkpoint import read_training_tensors
from pacman_ros.policy.inference import load_policy
from pacman_ros.rl.param_projection import fold, principal_basis, unfold
from pacman_ros.rl.sac import EnsembleSAC, SACConfig
from pacman_ros.rl.trainer import train_committee
from tests.support.resume_check import assert_halves_match

REPO = Path(__file__).parents[2]
OBS, ACT, TASKS, PARAMS = 5, 2, 6, 400  # a few tasks described by many numbers, as text embeddings are
CONFIG = SACConfig(
    hidden=(16, 16), batch_size=16, learning_starts=20, matmul_dtype="float32", threads=1, project_params=True
)


def _table(seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(TASKS, PARAMS))


def test_the_basis_spans_the_table_whatever_the_row_order() -> None:
    table = _table()
    centred = table - table.mean(0)
    basis = principal_basis(centred)
    assert basis.shape == (PARAMS, TASKS - 1)  # centred rows lose one direction
    np.testing.assert_allclose(basis.T @ basis, np.eye(TASKS - 1), atol=1e-12)
    np.testing.assert_allclose(centred @ basis @ basis.T, centred, atol=1e-10)  # nothing of a training task lost
    np.testing.assert_allclose(principal_basis(centred[::-1]), basis, atol=1e-10)  # signs fixed, not left to SVD
    assert principal_basis(np.zeros((1, PARAMS))).shape == (PARAMS, 0)


def test_fold_then_unfold_gives_the_learners_tensors_back() -> None:
    rng = np.random.default_rng(1)
    basis = principal_basis(_table())
    r = basis.shape[1]
    tensors = {
        "actor.hidden.0.weight": rng.normal(size=(OBS + r, 16)).astype(np.float32),
        "train.critic.1.0.weight": rng.normal(size=(OBS + r + ACT, 16)).astype(np.float32),
        "actor.mean.bias": rng.normal(size=ACT).astype(np.float32),
    }
    folded = fold(tensors, basis, OBS)
    assert folded["actor.hidden.0.weight"].shape == (OBS + PARAMS, 16)
    assert folded["train.critic.1.0.weight"].shape == (OBS + PARAMS + ACT, 16)
    back = unfold(folded, basis, OBS)
    for name, t in tensors.items():
        np.testing.assert_allclose(back[name], t, atol=1e-5)


def _trained_learner() -> EnsembleSAC:
    rng = np.random.default_rng(2)
    learner = EnsembleSAC(2, OBS, ACT, _table(), -np.ones(ACT), np.ones(ACT), CONFIG, capacity=200)
    for _ in range(40):
        learner.observe(
            rng.normal(size=(2, OBS)), rng.normal(size=(2, OBS)), rng.uniform(-1, 1, (2, ACT)), rng.normal(size=2),
            np.zeros(2), rng.integers(0, TASKS, 2),
        )  # fmt: skip
    for _ in range(5):
        learner.update()
    return learner


def test_a_checkpoint_keeps_the_full_input_and_acts_as_the_learner_did(tmp_path: Path) -> None:
    learner = _trained_learner()
    assert learner.input_param_dim == TASKS - 1
    assert learner.actor.net.layers[0].weight.shape[1] == OBS + TASKS - 1  # the networks see 5 numbers, not 400
    path = learner.save_member(1, tmp_path / "member.safetensors", "test_family")
    meta, tensors, _ = read_training_tensors(path)
    assert meta.param_dim == PARAMS and tensors["actor.hidden.0.weight"].shape == (OBS + PARAMS, 16)
    assert tensors["train.target.0.0.weight"].shape == (OBS + PARAMS + ACT, 16)

    obs = np.random.default_rng(3).normal(size=(TASKS, OBS))
    policy = load_policy(path)  # numpy inference, what a node runs
    with torch.no_grad():
        want = np.stack([learner.act(np.stack([o, o]), np.array([t, t]), deterministic=True)[1]
                         for t, o in enumerate(obs)])  # fmt: skip
    np.testing.assert_allclose(policy.act(obs, _table()), want, atol=1e-4)

    stats = (learner.param_mean, learner.param_std)
    for project in (True, False):  # a checkpoint of a projecting learner loads into either kind
        config = SACConfig(**{**CONFIG.__dict__, "project_params": project})
        other = EnsembleSAC(1, OBS, ACT, _table(), -np.ones(ACT), np.ones(ACT), config, capacity=10, param_stats=stats)
        other.load_member(0, path, "test_family")
        got = np.stack([other.act(o[None], np.array([t]), deterministic=True)[0] for t, o in enumerate(obs)])
        np.testing.assert_allclose(got, want, atol=1e-4)


def _train(out: Path, steps: int) -> None:
    train_committee("halfcheetah_vel", 2, 0.8, "gia", steps, out, config=CONFIG, progress=False, save_every=50)


def test_half_resume_half_is_bit_identical_with_projected_params(tmp_path: Path) -> None:
    steps = 130  # per member: the half ends after learning_starts
    straight, halves = tmp_path / "straight", tmp_path / "halves"
    _train(straight, steps)
    doc, _ = assert_halves_match(_train, straight, halves, steps)
    assert doc["config"]["project_params"]


def test_the_spec_passes_the_option_and_refuses_a_non_boolean() -> None:
    doc = yaml.safe_load((REPO / "experiments" / "smoke.yaml").read_text())
    doc["sac"] = doc.get("sac", {}) | {"project_params": True}
    spec = parse_spec(json.loads(json.dumps(doc)))
    assert _sac_config(spec, 0, "cpu").project_params
    doc["sac"]["project_params"] = 1
    with pytest.raises(SpecError, match=r"sac\.project_params"):
        parse_spec(doc)
