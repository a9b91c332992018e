"""Checkpoint round trips and refusals: what a policy node relies on before it runs a member."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.numpy import save as st_save

from pacman_ros.policy.checkpoint import (
    CheckpointError,
    CheckpointMeta,
    actor_shapes,
    content_sha256,
    read_checkpoint,
    read_training_tensors,
    save_member_files,
    save_policy,
)
from pacman_ros.policy.inference import load_policy
from pacman_ros.rl.ensemble_checkpoint import init_policy_checkpoint, load_member_into, member_tensors
from pacman_ros.rl.networks import EnsembleActor, EnsembleTwinCritic

OBS, ACT, PAR = 17, 6, 1


@pytest.fixture()
def ckpt(tmp_path: Path) -> Path:
    return init_policy_checkpoint(
        tmp_path / "m.safetensors",
        family="halfcheetah_vel",
        obs_dim=OBS,
        act_dim=ACT,
        param_dim=PAR,
        seed=3,
        hidden=(32, 32),
    )


def test_round_trip_identical_actions(ckpt: Path, tmp_path: Path) -> None:
    policy = load_policy(ckpt, family="halfcheetah_vel", obs_dim=OBS, act_dim=ACT, param_dim=PAR)
    rng = np.random.default_rng(0)
    obs, params = rng.normal(size=(50, OBS)), rng.uniform(0, 3, size=(50, PAR))
    # saving what was loaded and loading again gives bit-identical actions
    meta, tensors, _ = read_checkpoint(ckpt)
    again = load_policy(save_policy(tmp_path / "copy.safetensors", meta, tensors))
    np.testing.assert_array_equal(policy.act(obs, params), again.act(obs, params))
    assert policy.sha256 == again.sha256
    a = policy.act(obs[0], params[0])
    assert a.shape == (ACT,) and a.dtype == np.float64 and np.all(np.abs(a) <= 1)
    np.testing.assert_array_equal(a, policy.act(obs[0], params[0]))  # deterministic


def test_numpy_policy_matches_torch_actor(tmp_path: Path) -> None:
    """The deployed numpy Policy computes what the batched torch actor computes for that member."""
    torch.manual_seed(0)
    k, hidden = 3, (16, 16)
    low, high = torch.tensor([-2.0, -1.0]), torch.tensor([2.0, 0.5])
    actor = EnsembleActor(k, 4 + 2, 2, hidden, low, high)
    critic, target = EnsembleTwinCritic(k, 8, hidden), EnsembleTwinCritic(k, 8, hidden)
    log_alpha = torch.zeros(k)
    obs_mean, obs_std = np.array([0.1, 0.2, -0.3, 0.0]), np.array([1.0, 2.0, 0.5, 3.0])
    par_mean, par_std = np.array([1.5, 0.0]), np.array([0.8, 1.0])
    meta = CheckpointMeta(
        "toy",
        4,
        2,
        2,
        hidden,
        123,
        tuple(obs_mean),
        tuple(obs_std),
        tuple(par_mean),
        tuple(par_std),
        (-2.0, -1.0),
        (2.0, 0.5),
    )
    obs, params = np.random.default_rng(1).normal(size=(10, 4)), np.random.default_rng(2).normal(size=(10, 2))
    x = torch.tensor(
        np.concatenate([(obs - obs_mean) / obs_std, (params - par_mean) / par_std], 1), dtype=torch.float32
    )
    with torch.no_grad():
        want = actor.deterministic(x.expand(k, -1, -1)).numpy()
    for m in range(k):
        path = save_member_files(
            tmp_path / f"m{m}.safetensors", meta, member_tensors(actor, m, critic, target, log_alpha)
        )
        got = load_policy(path).act(obs, params)
        np.testing.assert_allclose(got, want[m], atol=1e-5)
    # training state survives a round trip into a fresh ensemble slot
    actor2, critic2, target2 = (
        EnsembleActor(k, 6, 2, hidden, low, high),
        EnsembleTwinCritic(k, 8, hidden),
        EnsembleTwinCritic(k, 8, hidden),
    )
    log_alpha2 = torch.ones(k)
    _, tensors, _ = read_training_tensors(tmp_path / "m1.safetensors")  # the actor, and the state beside it
    load_member_into(tensors, 2, actor2, critic2, target2, log_alpha2)
    back = member_tensors(actor2, 2, critic2, target2, log_alpha2)
    for name, value in member_tensors(actor, 1, critic, target, log_alpha).items():
        np.testing.assert_array_equal(back[name], value, err_msg=name)


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda b: b"", "empty"),
        (lambda b: b[:5], "truncated"),
        (lambda b: b[: len(b) // 2], "truncated"),
        (lambda b: b[:-7], "truncated"),
        (lambda b: np.random.default_rng(0).bytes(len(b)), "not a safetensors file"),
        (lambda b: b[:-40] + bytes(x ^ 0xFF for x in b[-40:]), "corrupt"),
    ],
)
def test_damaged_files_refused(ckpt: Path, damage, message: str) -> None:
    ckpt.write_bytes(damage(ckpt.read_bytes()))
    with pytest.raises(CheckpointError, match=message):
        load_policy(ckpt)


def test_missing_and_directory_refused(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match="does not exist"):
        load_policy(tmp_path / "nope.safetensors")
    with pytest.raises(CheckpointError, match="directory"):
        load_policy(tmp_path)


def test_wrong_expectations_refused(ckpt: Path) -> None:
    for kwargs, field in [
        ({"family": "humanoid_dir"}, "family"),
        ({"obs_dim": 18}, "obs_dim"),
        ({"act_dim": 4}, "act_dim"),
        ({"param_dim": 2}, "param_dim"),
    ]:
        with pytest.raises(CheckpointError, match=field):
            load_policy(ckpt, **kwargs)


def _rewrite(path: Path, tensors: dict, meta: object, fmt: str = "pacman-policy/2") -> None:
    """Write a file with hand-made metadata, bypassing save_policy's checks; the sha256 matches it."""
    header = {"format": fmt, "meta": meta, "sha256": content_sha256(meta, tensors)}  # type: ignore[arg-type]
    path.write_bytes(st_save(tensors, metadata={"pacman_checkpoint": json.dumps(header)}))


def test_wrong_shapes_and_lying_metadata_refused(ckpt: Path) -> None:
    meta, tensors, _ = read_checkpoint(ckpt)
    good = meta.to_dict()
    # a tensor whose shape disagrees with the metadata
    bad = dict(tensors)
    bad["actor.hidden.0.weight"] = np.zeros((OBS + PAR + 1, 32), np.float32)
    _rewrite(ckpt, bad, good)
    with pytest.raises(CheckpointError, match="shape"):
        load_policy(ckpt)
    # metadata claiming another architecture than the tensors have
    for field, value, message in [
        ("obs_dim", OBS + 1, "shape"),
        ("hidden", [64, 64], "shape"),
        ("hidden", [32], "missing"),
        ("obs_mean", [0.0] * 3, "obs_mean"),
        ("param_std", [0.0], "std"),
        ("action_low", [2.0] * ACT, "action_low"),
        ("steps", -1, "steps"),
        ("activation", "tanh", "activation"),
    ]:
        _rewrite(ckpt, tensors, good | {field: value})
        with pytest.raises(CheckpointError, match=message):
            load_policy(ckpt)
    _rewrite(ckpt, tensors, {k: v for k, v in good.items() if k != "family"})
    with pytest.raises(CheckpointError, match="missing"):
        load_policy(ckpt)
    _rewrite(ckpt, tensors, "a string")
    with pytest.raises(CheckpointError, match="JSON object"):
        load_policy(ckpt)
    ckpt.write_bytes(st_save(tensors, metadata={"pacman_checkpoint": "{not json"}))
    with pytest.raises(CheckpointError, match="JSON"):
        load_policy(ckpt)
    ckpt.write_bytes(st_save(tensors))
    with pytest.raises(CheckpointError, match="not a pacman policy"):
        load_policy(ckpt)
    _rewrite(ckpt, tensors, good, fmt="something-else")
    with pytest.raises(CheckpointError, match="format"):
        load_policy(ckpt)
    extra = dict(tensors) | {"evil": np.zeros(3, np.float32)}
    _rewrite(ckpt, extra, good)
    with pytest.raises(CheckpointError, match="unexpected"):
        load_policy(ckpt)
    wrong_dtype = dict(tensors) | {"actor.mean.bias": tensors["actor.mean.bias"].astype(np.float64)}
    _rewrite(ckpt, wrong_dtype, good)
    with pytest.raises(CheckpointError, match="float32"):
        load_policy(ckpt)


def test_the_sha256_covers_the_metadata_as_stored(ckpt: Path) -> None:
    """The hash is over the parsed meta: layout does not matter, any change to a stored value does."""
    data = ckpt.read_bytes()
    header = json.loads(data[8 : 8 + int.from_bytes(data[:8], "little")])
    doc = json.loads(header["__metadata__"]["pacman_checkpoint"])
    meta, tensors, _ = read_checkpoint(ckpt)
    assert doc["format"] == "pacman-policy/2" and doc["sha256"] == content_sha256(doc["meta"], tensors)
    relaid = json.dumps(
        {"sha256": doc["sha256"], "meta": dict(reversed(doc["meta"].items())), "format": doc["format"]}, indent=3
    )
    ckpt.write_bytes(st_save(tensors, metadata={"pacman_checkpoint": relaid}))
    assert load_policy(ckpt).meta == meta
    # the same numbers, one of them written as an int: CheckpointMeta would be equal, the stored meta is not
    doc["meta"]["action_high"][0] = 1
    ckpt.write_bytes(st_save(tensors, metadata={"pacman_checkpoint": json.dumps(doc)}))
    with pytest.raises(CheckpointError, match="corrupt: the metadata or tensors do not match the stored sha256"):
        load_policy(ckpt)


def test_save_refuses_inconsistent_input(tmp_path: Path, ckpt: Path) -> None:
    meta, tensors, _ = read_checkpoint(ckpt)
    del tensors["actor.mean.bias"]
    with pytest.raises(CheckpointError, match="missing"):
        save_policy(tmp_path / "x.safetensors", meta, tensors)
    assert not (tmp_path / "x.safetensors").exists()
    assert set(actor_shapes(meta)) - set(tensors) == {"actor.mean.bias"}


def test_act_rejects_bad_input(ckpt: Path) -> None:
    policy = load_policy(ckpt)
    with pytest.raises(ValueError, match="observation"):
        policy.act(np.zeros(OBS + 1), np.zeros(PAR))
    with pytest.raises(ValueError, match="params"):
        policy.act(np.zeros(OBS), np.zeros(PAR + 2))
    with pytest.raises(ValueError, match="finite"):
        policy.act(np.full(OBS, np.nan), np.zeros(PAR))
    assert policy.act(np.zeros((4, OBS)), np.zeros(PAR)).shape == (4, ACT)  # params broadcast over a batch
