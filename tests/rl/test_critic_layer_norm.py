"""Layer-normalised critics (SACConfig.critic_layer_norm): per member, saved, resumed, fine-tuned, refused."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from pacman_ros.committee.directory import checkpoint_path
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.experiments.spec import SpecError, parse_spec
from pacman_ros.experiments.trial import _sac_config
from pacman_ros.policy.checkpoint import CheckpointError, critic_layer_norm, read_training_tensors
from pacman_ros.rl.evaluate import few_shot
from pacman_ros.rl.networks import EnsembleMLP, EnsembleTwinCritic
from pacman_ros.rl.sac import EnsembleSAC, SACConfig
from pacman_ros.rl.trainer import train_committee
from tests.support.resume_check import assert_halves_match

REPO = Path(__file__).parents[2]
CONFIG = SACConfig(
    hidden=(32, 32), batch_size=32, learning_starts=60, matmul_dtype="float32", threads=1, critic_layer_norm=True
)
STEPS = 260  # per member, as in test_resume: the half ends mid-episode and after learning_starts


def _train(out: Path, steps: int, config: SACConfig = CONFIG) -> None:
    train_committee("halfcheetah_vel", 2, 0.8, "gia", steps, out, config=config, progress=False, save_every=50)


def test_members_do_not_mix_and_a_layers_scale_is_normalised_away() -> None:
    torch.manual_seed(0)
    big, small = EnsembleMLP(3, (5, 16, 16, 2), layer_norm=True), EnsembleMLP(1, (5, 16, 16, 2), layer_norm=True)
    with torch.no_grad():
        for b, s in zip([*big.layers, *big.norms], [*small.layers, *small.norms]):
            b.weight.normal_()  # gains away from 1, so they take part
            s.weight.copy_(b.weight[1:2])
            s.bias.copy_(b.bias[1:2])
    x = torch.randn(3, 8, 5)
    want = big(x)
    torch.testing.assert_close(want[1:2], small(x[1:2]))
    with torch.no_grad():  # a member's first layer scaled: the normalisation takes the scale out
        big.layers[0].weight[0] *= 7
        big.layers[0].bias[0] *= 7
    got = big(x)
    torch.testing.assert_close(got, want, atol=1e-4, rtol=1e-4)


def test_frozen_gains_get_no_gradient() -> None:
    critic = EnsembleTwinCritic(2, 4, (8,), layer_norm=True)
    x = torch.randn(2, 3, 4, requires_grad=True)
    critic(x, critic.net.weights(frozen=True)).sum().backward()
    assert x.grad is not None and all(p.grad is None for p in critic.parameters())
    critic(x).sum().backward()
    assert all(n.weight.grad is not None for n in critic.net.norms)


@pytest.fixture(scope="module")
def straight(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("straight")
    _train(out, STEPS)
    return out


def test_half_resume_half_is_bit_identical_with_normalised_critics(straight: Path, tmp_path: Path) -> None:
    _, tensors = assert_halves_match(_train, straight, tmp_path / "halves", STEPS)
    assert any(".norms." in name for name in tensors)


def test_a_member_says_its_critics_are_normalised_and_a_plain_learner_refuses_it(straight: Path) -> None:
    path = checkpoint_path(straight, load_manifest(straight).members[0])
    meta, tensors, _ = read_training_tensors(path)  # the member file and the training state beside it
    assert critic_layer_norm(tensors)
    assert tensors["train.target.1.1.norm.bias"].shape == (32,)
    table = np.zeros((1, meta.param_dim))
    low, high = np.array(meta.action_low), np.array(meta.action_high)
    for config in (CONFIG, SACConfig(hidden=(32, 32), threads=1)):
        stats = (np.array(meta.param_mean), np.array(meta.param_std))
        learner = EnsembleSAC(1, meta.obs_dim, meta.act_dim, table, low, high, config, capacity=10, param_stats=stats)
        if config.critic_layer_norm:
            learner.load_member(0, path, meta.family)
        else:
            with pytest.raises(CheckpointError, match="critic_layer_norm=True"):
                learner.load_member(0, path, meta.family)


def test_few_shot_fine_tunes_a_member_with_its_own_critics(straight: Path) -> None:
    """The fine-tuning learner takes the member's architecture, whatever config it is given."""
    config = SACConfig(threads=1, learning_starts=40)
    (result,) = few_shot(straight, shots=1, finetune_steps=80, episodes=1, config=config, task_ids=["vel_3.000"])
    assert result.after is not None and np.isfinite(result.after.mean_return)


def test_the_spec_passes_the_option_and_refuses_a_non_boolean() -> None:
    doc = yaml.safe_load((REPO / "experiments" / "smoke.yaml").read_text())
    doc["sac"] = doc.get("sac", {}) | {"critic_layer_norm": True}
    spec = parse_spec(json.loads(json.dumps(doc)))
    assert _sac_config(spec, 0, "cpu").critic_layer_norm
    doc["sac"]["critic_layer_norm"] = "yes"
    with pytest.raises(SpecError, match=r"sac\.critic_layer_norm"):
        parse_spec(doc)
