"""Policies from the exporters other tools ship, run through pacman-import: each test runs the exporter's own code.

- Stable-Baselines3 (2.9): a tiny PPO and a tiny SAC trained on HalfCheetahVel at one target, exported the way SB3's
  documentation shows (docs/guide/export.rst: the ``OnnxableSB3Policy`` wrapper around ``model.policy`` for PPO, around
  ``model.policy.actor`` for SAC, then ``torch.onnx.export``), straight from the model in memory (an SB3 .zip holds
  pickles: nothing here loads one). Imported, scored by pacman-eval, and matching ``model.predict(obs,
  deterministic=True)`` to 1e-5 on the observations of an episode (PPO's actions clipped as predict clips them).
  Then launched: each member's policy node acts on the graph over DDS, its actions the member file's (1e-5).
- RSL-RL (rsl-rl-lib 6.1): an actor with its empirical observation normaliser, exported by
  ``OnPolicyRunner.export_policy_to_onnx`` (the model's ``as_onnx``, torch's default exporter, which writes the weights
  to policy.onnx.data beside the graph), once feed-forward (MLPModel) and once recurrent (RNNModel, LSTM: inputs obs,
  h_in, c_in; outputs actions, h_out, c_out). The recurrent member steps two episodes as the policy node steps it
  (nodes/recurrent_state.py) and matches the same actor stepped in torch with its own hidden state, reset between
  episodes, to 1e-5.
- TorchScript (Isaac Lab's and RSL-RL's policy.pt): ``OnPolicyRunner.export_policy_to_jit`` of the same actor,
  imported by converting it where torch is installed (torch.jit.load only: torch.load and pickle are made to fail
  here), or refused with the command that installs torch; RSL-RL's recurrent TorchScript, which keeps its state
  inside the module, is refused.
"""

from __future__ import annotations

import dataclasses
import json
import pickle
import subprocess
import sys
import types
import warnings
from pathlib import Path

import numpy as np
import onnx
import pytest
import torch
import yaml
from rsl_rl.models.mlp_model import MLPModel
from rsl_rl.models.rnn_model import RNNModel
from rsl_rl.runners.on_policy_runner import OnPolicyRunner
from stable_baselines3 import PPO, SAC
from tensordict import TensorDict

from harness.graph import Probe, serving_graph, wait_until, write_params
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.nodes.recurrent_state import StateKeeper
from pacman_ros.policy.onnx_member import OnnxPolicy, load_listed_onnx
from pacman_ros.sim.env import make_env
from pacman_ros.tasks.registry import get_family
from pacman_ros.tools import import_members, torchscript

FAMILY = get_family("halfcheetah_vel")  # 17 observations, 6 actions in [-1, 1]
SLOW, FAST = FAMILY.get_task("vel_1.000"), FAMILY.get_task("vel_2.000")
TOLERANCE = 1e-5


@pytest.fixture(autouse=True)
def one_thread() -> None:
    torch.set_num_threads(1)


def import_committee(tmp_path: Path, members: list[dict]) -> tuple[Path, str]:
    """pacman-import on ``members`` (files in tmp_path); the committee and what the import printed."""
    spec = tmp_path / "members.yaml"
    spec.write_text(yaml.safe_dump({"family": FAMILY.name, "epsilon": 0.5, "members": members}))
    out = subprocess.run(
        [sys.executable, "-m", "pacman_ros.tools.import_members", str(spec), str(tmp_path / "committee")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    return tmp_path / "committee", out.stdout


def evaluate(committee: Path, *tasks: str) -> list[dict]:
    """pacman-eval: every member one episode on each task."""
    out = subprocess.run(
        [sys.executable, "-m", "pacman_ros.tools.evaluate", "--committee", str(committee), "--tasks", ",".join(tasks),
         "--episodes", "1", "--json", "--no-progress"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    results = json.loads(out.stdout)["tasks"]
    assert [r["task_id"] for r in results] == list(tasks)
    assert all(np.isfinite(r["member_returns"]).all() for r in results)
    return results


def members_of(committee: Path) -> list[OnnxPolicy]:
    return [load_listed_onnx(committee, m, FAMILY) for m in load_manifest(committee).members]


def episode(policy: object, task_seed: int, steps: int) -> np.ndarray:
    """Observations of ``policy`` (anything with act(obs) -> action) acting on the slow task."""
    rows = []
    with make_env(FAMILY, SLOW, seed=task_seed) as env:
        obs, _ = env.reset(seed=task_seed)
        for _ in range(steps):
            rows.append(obs)
            obs, _, terminated, truncated, _ = env.step(policy.act(obs))  # type: ignore[attr-defined]
            if terminated or truncated:
                break
    return np.stack(rows)


# -- Stable-Baselines3 -----------------------------------------------------------------------------------------------


class OnnxableSB3Policy(torch.nn.Module):
    """SB3's documented wrapper: the policy's own forward, deterministic (PPO: actions, values, log-probabilities)."""

    def __init__(self, policy: torch.nn.Module) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, observation: torch.Tensor) -> tuple[torch.Tensor, ...]:
        return self.policy(observation, deterministic=True)


class OnnxableSACActor(torch.nn.Module):
    """SB3's documented SAC export: the actor alone, deterministic (tanh-squashed actions in [-1, 1])."""

    def __init__(self, actor: torch.nn.Module) -> None:
        super().__init__()
        self.actor = actor

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        return self.actor(observation, deterministic=True)


def sb3_export(module: torch.nn.Module, model: PPO | SAC, path: Path) -> Path:
    """The documented torch.onnx.export lines; dynamo=False since torch 2.9 defaults to the dynamo exporter, which
    cannot trace SB3's Normal distribution (a data-dependent guard)."""
    dummy_input = torch.randn(1, *model.observation_space.shape)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(module, dummy_input, str(path), opset_version=17, input_names=["input"], dynamo=False)
    return path


@dataclasses.dataclass
class Sb3:
    """The two trained models, their exported files and the committee pacman-import made of them."""

    ppo: PPO
    sac: SAC
    files: Path
    members: list[dict]  # pacman-import's members file, PPO's output not named yet
    committee: Path  # imported from them, PPO's action output named (its first, as SB3's forward returns them)


@pytest.fixture(scope="module")
def sb3(tmp_path_factory: pytest.TempPathFactory) -> Sb3:
    """A tiny PPO (target 1.0) and a tiny SAC (target 2.0), trained and exported as SB3's documentation shows."""
    torch.set_num_threads(1)
    tmp_path = tmp_path_factory.mktemp("sb3")
    ppo = PPO("MlpPolicy", make_env(FAMILY, SLOW, seed=0), n_steps=64, batch_size=32, n_epochs=2, seed=0,
              policy_kwargs={"net_arch": [32, 32]}, device="cpu")  # fmt: skip
    ppo.learn(256)
    sac = SAC("MlpPolicy", make_env(FAMILY, FAST, seed=1), learning_starts=64, batch_size=32, seed=1,
              policy_kwargs={"net_arch": [32, 32]}, device="cpu")  # fmt: skip
    sac.learn(256)
    sb3_export(OnnxableSB3Policy(ppo.policy), ppo, tmp_path / "ppo.onnx")
    sb3_export(OnnxableSACActor(sac.policy.actor), sac, tmp_path / "sac.onnx")
    members = [
        {"onnx": "ppo.onnx", "input": "observation", "trained_for": [1.0]},
        {"onnx": "sac.onnx", "input": "observation", "trained_for": [2.0]},
    ]
    first = onnx.load(str(tmp_path / "ppo.onnx")).graph.output[0].name
    spec = tmp_path / "graph_members.yaml"
    named = [{**members[0], "output_name": first}, members[1]]
    spec.write_text(yaml.safe_dump({"family": FAMILY.name, "epsilon": 0.5, "members": named}))
    assert import_members.main([str(spec), str(tmp_path / "graph_committee")]) == 0
    return Sb3(ppo, sac, tmp_path, members, tmp_path / "graph_committee")


def test_stable_baselines3_ppo_and_sac(sb3: Sb3, capsys: pytest.CaptureFixture[str]) -> None:
    ppo, sac, tmp_path, members = sb3.ppo, sb3.sac, sb3.files, sb3.members
    # PPO's three outputs are named by the exporter ('53', '24', ...): the import lists them and output_name picks
    outputs = [o.name for o in onnx.load(str(tmp_path / "ppo.onnx")).graph.output]
    assert len(outputs) == 3
    spec = tmp_path / "members.yaml"
    spec.write_text(yaml.safe_dump({"family": FAMILY.name, "epsilon": 0.5, "members": members}))
    capsys.readouterr()
    assert import_members.main([str(spec), str(tmp_path / "refused")]) == 2
    assert f"the graph has outputs {outputs}: name the one holding the actions" in capsys.readouterr().err
    members[0]["output_name"] = outputs[0]  # SB3's forward returns the actions first
    committee, printed = import_committee(tmp_path, members)
    assert "2 members of halfcheetah_vel" in printed

    ppo_member, sac_member = members_of(committee)
    low, high = sac.action_space.low, sac.action_space.high
    for model, member, unscale in ((ppo, ppo_member, False), (sac, sac_member, True)):
        obs = episode(types.SimpleNamespace(act=lambda o, m=model: m.predict(o, deterministic=True)[0]), 0, 64)
        expected = model.predict(obs, deterministic=True)[0]
        got = member.act(obs, np.zeros((len(obs), 1)))
        # predict clips PPO's Gaussian mean to the action space and unscales SAC's squashed action to it
        got = low + 0.5 * (got + 1.0) * (high - low) if unscale else np.clip(got, low, high)
        assert np.max(np.abs(got - expected)) <= TOLERANCE, type(model).__name__
    (slow, fast) = evaluate(committee, "vel_1.000", "vel_2.000")
    assert slow["selected"] == 0 and fast["selected"] == 1


def test_the_imported_sb3_members_serve_on_the_graph(sb3: Sb3, probe: Probe, tmp_path: Path) -> None:
    """The same committee launched (pacman-launch: the sim, the selector, a policy node per member, over DDS):
    PPO's node acts on the task 1.0, SAC's once the task moves to 2.0, and every action heard is the member file's
    answer to the observation it answers (1e-5), as offline."""
    committee = sb3.committee
    offline = members_of(committee)
    params = write_params(tmp_path / "graph.yaml", committee, task_id="vel_1.000", k=2)
    mark, seen = len(probe.actions), len(probe.observations)
    try:
        with serving_graph(params, probe, member=0):
            probe.publish_task(parameters=[2.0])
            wait_until(lambda: sum(a.member == 1 for a in probe.actions[mark:]) > 20, 60, "actions of SAC's member")
    finally:
        probe.close()  # before the graph stops (harness.graph.Probe.close); the module's last graph
    observations = {(o.episode, o.step): np.array(o.observation) for o in probe.observations[seen:]}
    compared = {0: 0, 1: 0}
    for action in probe.actions[mark:]:
        obs = observations.get((action.episode, action.step))
        if obs is None:
            continue  # an observation the probe missed
        task = [1.0] if action.member == 0 else [2.0]
        expected = offline[action.member].act(obs, np.array(task))
        assert np.max(np.abs(np.array(action.action) - expected)) <= TOLERANCE, (action.member, action.step)
        compared[action.member] += 1
    assert compared[0] > 0 and compared[1] > 0, compared


# -- RSL-RL ----------------------------------------------------------------------------------------------------------


def rsl_actor(cls: type[MLPModel], **kwargs: object) -> MLPModel:
    """An actor as RSL-RL's PPO builds one (a Gaussian head, the empirical normaliser), its normaliser fed with
    observations of the environment as a rollout would."""
    torch.manual_seed(0)
    sample = TensorDict({"policy": torch.zeros(1, FAMILY.obs_dim)}, batch_size=[1])
    model = cls(sample, {"actor": ["policy"]}, "actor", FAMILY.action_dim, hidden_dims=(32, 32),
                obs_normalization=True, distribution_cfg={"class_name": "GaussianDistribution"}, **kwargs)  # fmt: skip
    rollout = episode(types.SimpleNamespace(act=lambda o: np.zeros(FAMILY.action_dim)), 3, 200)
    model.train()
    model.update_normalization(
        TensorDict({"policy": torch.tensor(rollout, dtype=torch.float32)}, batch_size=[len(rollout)])
    )
    model.eval()
    assert float(model.obs_normalizer.std.min()) != 1.0  # trained statistics, not the identity
    return model


def runner_of(model: MLPModel) -> types.SimpleNamespace:
    """What OnPolicyRunner's export methods read of the runner: its algorithm's policy."""
    return types.SimpleNamespace(alg=types.SimpleNamespace(get_policy=lambda: model))


def torch_act(model: MLPModel, obs: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        return model(TensorDict({"policy": torch.tensor(obs, dtype=torch.float32)}, batch_size=[len(obs)])).numpy()


def test_rsl_rl_feed_forward_and_recurrent(tmp_path: Path) -> None:
    mlp, lstm = rsl_actor(MLPModel), rsl_actor(RNNModel, rnn_type="lstm", rnn_hidden_dim=16)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        OnPolicyRunner.export_policy_to_onnx(runner_of(mlp), str(tmp_path / "mlp"))  # type: ignore[arg-type]
        OnPolicyRunner.export_policy_to_onnx(runner_of(lstm), str(tmp_path / "lstm"))  # type: ignore[arg-type]
    assert (tmp_path / "mlp" / "policy.onnx.data").exists()  # the weights beside the graph
    graph = onnx.load(str(tmp_path / "lstm" / "policy.onnx"), load_external_data=False).graph
    assert [i.name for i in graph.input] == ["obs", "h_in", "c_in"]
    assert [o.name for o in graph.output] == ["actions", "h_out", "c_out"]
    members = [
        {"onnx": "mlp/policy.onnx", "input": "observation", "trained_for": [1.0]},
        {"onnx": "lstm/policy.onnx", "input": "observation", "trained_for": [2.0]},  # h_in -> h_out by name
    ]
    committee, _ = import_committee(tmp_path, members)
    feed_forward, recurrent = members_of(committee)
    assert not feed_forward.recurrent and [(p.input, p.output, p.shape) for p in recurrent.meta.state] == [
        ("h_in", "h_out", (1, 1, 16)),
        ("c_in", "c_out", (1, 1, 16)),
    ]

    obs = episode(types.SimpleNamespace(act=lambda o: torch_act(mlp, o[None])[0]), 0, 100)
    assert np.max(np.abs(feed_forward.act(obs, np.zeros((len(obs), 1))) - torch_act(mlp, obs))) <= TOLERANCE

    # Two episodes as the policy node steps them (the episode number changes, the step starts at 0) against the actor
    # stepped in torch with its own hidden state, which RSL-RL resets between episodes.
    keeper, gaps = StateKeeper(), []
    for number, seed in enumerate((0, 1)):
        lstm.reset()
        with make_env(FAMILY, FAST, seed=seed) as env:
            o, _ = env.reset(seed=seed)
            for step in range(40):
                keeper.before_step(recurrent, number, step)
                action = recurrent.act(o, np.zeros(1))
                keeper.stepped(number, step)
                gaps.append(np.max(np.abs(action - torch_act(lstm, o[None])[0])))
                o, *_ = env.step(action)
    assert keeper.resets == 2 and max(gaps) <= TOLERANCE, max(gaps)
    lstm.reset()  # the state matters: from zeros, the last observation gets another action
    assert np.max(np.abs(torch_act(lstm, o[None])[0] - recurrent.act(o, np.zeros(1)))) > 1e-3
    evaluate(committee, "vel_2.000")  # each member one episode: the recurrent one from a zero state


# -- TorchScript -----------------------------------------------------------------------------------------------------


def test_a_torchscript_policy_is_converted_without_unpickling(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    mlp, lstm = rsl_actor(MLPModel), rsl_actor(RNNModel, rnn_type="lstm", rnn_hidden_dim=16)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # torch.jit.script's, in torch 2.10+
        OnPolicyRunner.export_policy_to_jit(runner_of(mlp), str(tmp_path / "mlp"))  # type: ignore[arg-type]
        OnPolicyRunner.export_policy_to_jit(runner_of(lstm), str(tmp_path / "lstm"))  # type: ignore[arg-type]

    def no_unpickling(*args: object, **kwargs: object) -> None:
        raise AssertionError("pacman-import unpickled a file")

    unpicklers = ((torch, "load"), (torch.serialization, "load"), (pickle, "load"), (pickle, "loads"))
    for owner, name in (*unpicklers, (pickle, "Unpickler")):
        monkeypatch.setattr(owner, name, no_unpickling)
    spec = tmp_path / "members.yaml"

    def run(file: str, out: str) -> tuple[int, str]:
        member = {"torchscript": file, "input": "observation", "trained_for": [1.0]}
        spec.write_text(yaml.safe_dump({"family": FAMILY.name, "epsilon": 0.5, "members": [member]}))
        capsys.readouterr()
        code = import_members.main([str(spec), str(tmp_path / out)])
        return code, capsys.readouterr().err.strip()

    assert run("mlp/policy.pt", "committee") == (0, "")
    (member,) = members_of(tmp_path / "committee")
    monkeypatch.undo()
    obs = episode(types.SimpleNamespace(act=lambda o: torch_act(mlp, o[None])[0]), 0, 100)
    assert np.max(np.abs(member.act(obs, np.zeros((len(obs), 1))) - torch_act(mlp, obs))) <= TOLERANCE

    code, line = run("lstm/policy.pt", "recurrent")
    assert code == 2 and "keeps a recurrent state inside" in line and "as_onnx" in line, line
    assert not (tmp_path / "recurrent").exists()
    monkeypatch.setattr(torchscript, "missing", lambda extra: ["torch"])  # an install without the training extra
    code, line = run("mlp/policy.pt", "without_torch")
    assert code == 2 and "pip install 'pacman-ros[train]'" in line and "\n" not in line, line
