"""ONNX members match Policy.act: pacman-export --onnx on the shipped HalfCheetahVel committee (trained
normalisation statistics and the environment's bounds), float32 by default, then onnxruntime and numpy on 1,000
observations recorded from the committee's own rollouts in the simulator, over tasks of every member: within
1e-5 of the action's half-range (the bounds are [-1, 1], so 1e-5 absolute); --dtype float64 within 1e-9."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import onnx
import pytest

from harness.graph import REPO
from pacman_ros.committee.control_period import control_period
from pacman_ros.committee.directory import checkpoint_path, member_onnx_name, onnx_path
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.policy.inference import load_committee_members
from pacman_ros.policy.onnx_member import INPUT, OUTPUT, load_listed_onnx
from pacman_ros.sim.env import make_env
from pacman_ros.tasks.family import Task, TaskFamily
from pacman_ros.tools import export

RECORDED = 1_000
SHIPPED = REPO / "committees" / "halfcheetah_vel"


@pytest.fixture(scope="module", params=["float32", "float64"])
def exported(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("onnx") / "committee"
    shutil.copytree(SHIPPED, directory)
    dtype = [] if request.param == "float32" else ["--dtype", "float64"]  # float32 is the default
    assert export.main(["--onnx", str(directory), *dtype]) == 0
    return directory


def tolerance(directory: Path) -> float:
    """What the exported graphs' element type allows: float32 rounding, or float64's order of additions."""
    model = onnx.load(str(directory / member_onnx_name(0)))
    return 1e-5 if model.graph.input[0].type.tensor_type.elem_type == onnx.TensorProto.FLOAT else 1e-9


def rollout_tasks(family: TaskFamily, directory: Path) -> list[Task]:
    """One training task of each member, then test tasks: 200-step episodes that fill RECORDED rows."""
    manifest = load_manifest(directory)
    own = [family.get_task(member.tasks[0]) for member in manifest.members]
    episodes = -(-RECORDED // family.max_episode_steps)
    return own + family.tasks("test")[: episodes - len(own)]


def recorded_observations(directory: Path) -> tuple[np.ndarray, np.ndarray]:
    """RECORDED observations of the committee acting in the simulator, each row with its episode's task
    parameters; the member the committee selects for the task acts."""
    manifest, family, policies = load_committee_members(directory)
    observations, params = [], []
    for seed, task in enumerate(rollout_tasks(family, directory)):
        policy = policies[manifest.select(task.params).member]
        with make_env(family, task, seed=seed) as env:
            obs, _ = env.reset(seed=seed)
            done = False
            while not done and len(observations) < RECORDED:
                observations.append(obs)
                params.append(task.params)
                obs, _, terminated, truncated, _ = env.step(policy.act(obs, task.params))
                done = terminated or truncated
    return np.stack(observations), np.stack(params)


def test_export_lists_every_onnx_member_with_its_sha256(exported: Path) -> None:
    manifest = load_manifest(exported)
    for member in manifest.members:
        assert member.onnx == member_onnx_name(member.index)
        assert onnx_path(exported, member).is_file() and member.onnx_sha256 is not None


def test_onnxruntime_matches_policy_act_on_recorded_observations(exported: Path) -> None:
    manifest, family, policies = load_committee_members(exported)
    obs, params = recorded_observations(exported)
    limit = tolerance(exported)
    assert obs.shape == (RECORDED, family.obs_dim)
    assert len({manifest.select(p).member for p in params}) == len(manifest.members)  # every member's tasks
    assert not np.allclose(policies[0].meta.obs_std, 1.0)  # trained statistics, not the identity
    for member, numpy_policy in zip(manifest.members, policies):
        onnx_policy = load_listed_onnx(exported, member, family)
        expected = numpy_policy.act(obs, params)
        batch = np.max(np.abs(onnx_policy.act(obs, params) - expected))
        one_by_one = max(np.max(np.abs(onnx_policy.act(o, p) - e)) for o, p, e in zip(obs, params, expected))
        assert batch <= limit and one_by_one <= limit, (member.index, batch, one_by_one)
        assert np.array_equal(onnx_policy.act(obs, params), onnx_policy.act(obs, params))  # deterministic


def test_the_graph_has_one_named_input_and_output_and_the_contract(exported: Path) -> None:
    model = onnx.load(str(exported / member_onnx_name(0)))
    assert [i.name for i in model.graph.input] == [INPUT] and [o.name for o in model.graph.output] == [OUTPUT]
    props = {p.key: p.value for p in model.metadata_props}
    assert set(props) == {"pacman_onnx", "control_period_s"}
    contract = json.loads(props["pacman_onnx"])
    assert contract["takes"] == "observation+task_parameters" and contract["format"] == "pacman-onnx/3"
    # the committee's control period (HalfCheetah's 0.05 s), for pacman-import and for other tools' readers
    assert contract["control_period_s"] == float(props["control_period_s"]) == control_period(load_manifest(exported))
    assert contract["state"] == []  # a feed-forward member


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
