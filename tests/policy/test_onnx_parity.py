"""ONNX members match Policy.act: pacman-export --onnx on a committee, then onnxruntime and numpy on 1,000
observations recorded from the member's own rollout in the simulator."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from pacman_ros.committee.directory import checkpoint_path, member_onnx_name, onnx_path
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.policy.inference import load_member
from pacman_ros.policy.onnx_member import INPUTS, OUTPUT, load_onnx_member
from pacman_ros.sim.env import make_env
from pacman_ros.tasks.registry import get_family
from pacman_ros.tools import export

RECORDED = 1_000


@pytest.fixture(scope="module")
def exported(committee: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("onnx") / "committee"
    shutil.copytree(committee, directory)
    assert export.main(["--onnx", str(directory)]) == 0
    return directory


def recorded_observations(policy, family, n: int) -> tuple[np.ndarray, np.ndarray]:
    """n observations of the policy acting in the simulator (resetting at each episode's end), with their task."""
    task = family.tasks("train")[0]
    env = make_env(family, task, seed=0)
    obs, _ = env.reset(seed=0)
    observations = []
    for _ in range(n):
        observations.append(obs)
        obs, _, terminated, truncated, _ = env.step(policy.act(obs, task.params))
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return np.stack(observations), np.broadcast_to(task.params, (n, family.param_dim))


def test_export_lists_every_onnx_member_with_its_sha256(exported: Path) -> None:
    manifest = load_manifest(exported)
    for member in manifest.members:
        assert member.onnx == member_onnx_name(member.index)
        assert onnx_path(exported, member).is_file() and member.onnx_sha256 is not None


def test_onnxruntime_matches_policy_act_on_recorded_observations(exported: Path) -> None:
    manifest = load_manifest(exported)
    family = get_family(manifest.family)
    member = manifest.members[1]
    numpy_policy = load_member(checkpoint_path(exported, member), family)
    onnx_policy = load_onnx_member(
        onnx_path(exported, member), family, sha256=member.onnx_sha256, source_sha256=member.sha256
    )
    obs, params = recorded_observations(numpy_policy, family, RECORDED)
    batch = np.max(np.abs(onnx_policy.act(obs, params) - numpy_policy.act(obs, params)))
    one_by_one = max(np.max(np.abs(onnx_policy.act(o, p) - numpy_policy.act(o, p))) for o, p in zip(obs, params))
    assert batch < 1e-5 and one_by_one < 1e-5, (batch, one_by_one)
    again = onnx_policy.act(obs, params)
    assert np.array_equal(again, onnx_policy.act(obs, params))  # deterministic


def test_the_graph_has_named_io_and_the_contract(exported: Path) -> None:
    import onnx

    model = onnx.load(str(exported / member_onnx_name(0)))
    assert [i.name for i in model.graph.input] == list(INPUTS) and [o.name for o in model.graph.output] == [OUTPUT]
    assert {p.key for p in model.metadata_props} == {"pacman_onnx"}


def test_a_bad_member_checkpoint_stops_the_export_and_writes_nothing(committee: Path, tmp_path: Path) -> None:
    directory = tmp_path / "committee"
    shutil.copytree(committee, directory)
    before = (directory / "committee.yaml").read_bytes()
    manifest = load_manifest(directory)
    path = checkpoint_path(directory, manifest.members[2])
    path.write_bytes(path.read_bytes()[:100])
    assert export.main(["--onnx", str(directory)]) == 2
    assert (directory / "committee.yaml").read_bytes() == before
    assert not list((directory / "members").glob("*.onnx"))
