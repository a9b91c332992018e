"""pacman-import on policies exported by torch.onnx.export (not by our exporter) and on member checkpoints: the
committee it writes (cover, epsilon, hashes, the members acting as their source models do), and the files it
refuses: one line naming the file, exit code 2, nothing written."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import onnx
import pytest
import torch
import yaml
from onnx import TensorProto, helper

from pacman_ros.committee.directory import checkpoint_path, sha256_file
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.policy.inference import load_member
from pacman_ros.policy.onnx_member import load_listed_onnx
from pacman_ros.tasks.registry import get_family
from pacman_ros.tools import import_members

FAMILY = get_family("halfcheetah_vel")  # 17 observations, 6 actions, 1 task parameter


def actor(width: int, act_dim: int = 6, seed: int = 0) -> torch.nn.Module:
    torch.manual_seed(seed)
    return torch.nn.Sequential(
        torch.nn.Linear(width, 16), torch.nn.ReLU(), torch.nn.Linear(16, act_dim), torch.nn.Tanh()
    )


def export(
    model: torch.nn.Module, path: Path, *inputs: int, batch: bool = True, outputs: list[str] | None = None
) -> Path:
    """``model`` through torch.onnx.export (the TorchScript exporter: the dynamo one needs onnxscript)."""
    names = ["obs", "task"][: len(inputs)]
    outputs = outputs or ["actions"]
    axes = {n: {0: "batch"} for n in [*names, *outputs]} if batch else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the exporter's deprecation notice
        torch.onnx.export(
            model,
            tuple(torch.zeros(1, w) for w in inputs),
            str(path),
            dynamo=False,
            input_names=names,
            output_names=outputs,
            dynamic_axes=axes,
        )
    return path


def write_spec(path: Path, members: list[dict], **top: object) -> Path:
    path.write_text(yaml.safe_dump({"family": FAMILY.name, **top, "members": members}))
    return path


def test_foreign_and_own_members_become_a_committee(tmp_path: Path, committee: Path) -> None:
    specialist = actor(17, seed=1)
    export(specialist, tmp_path / "runner.onnx", 17)
    conditioned = actor(18, seed=2)
    export(conditioned, tmp_path / "conditioned.onnx", 18, batch=False)  # a fixed batch of 1: row by row
    mean, std = np.linspace(-1, 1, 17), np.linspace(0.5, 2, 17)
    np.savez(tmp_path / "stats.npz", mean=mean, std=std)
    own = checkpoint_path(committee, load_manifest(committee).members[0])
    spec = write_spec(
        tmp_path / "members.yaml",
        [
            {"checkpoint": str(own), "trained_for": [[0.25], [0.75]], "name": "ours"},
            {"onnx": "runner.onnx", "input": "observation", "normaliser": "stats.npz", "trained_for": [[2.0], [3.0]]},
            {"onnx": "conditioned.onnx", "input": "observation+task_parameters", "trained_for": ["vel_1.500"]},
        ],
    )
    assert import_members.main([str(spec), str(tmp_path / "out")]) == 0
    manifest = load_manifest(tmp_path / "out")  # every listed file checked against its sha256
    assert [m.representative.tolist() for m in manifest.members] == [[0.5], [2.5], [1.5]]
    assert manifest.epsilon == pytest.approx(0.5) and manifest.coverage == 1.0 and manifest.method == "manual"
    assert [m.name for m in manifest.members] == ["ours", "member_1", "member_2"]
    assert sha256_file(checkpoint_path(tmp_path / "out", manifest.members[0])) == sha256_file(own)
    assert manifest.members[1].checkpoint is None and all(m.onnx_sha256 for m in manifest.members)

    rng = np.random.default_rng(0)
    obs, params = rng.normal(size=(32, 17)), rng.uniform(0, 3, size=(32, 1))
    policies = [load_listed_onnx(tmp_path / "out", m, FAMILY) for m in manifest.members]
    with torch.no_grad():
        runner = specialist(torch.tensor((obs - mean) / std, dtype=torch.float32)).numpy()
        both = conditioned(torch.tensor(np.concatenate([obs, params], 1), dtype=torch.float32)).numpy()
    assert np.max(np.abs(policies[1].act(obs, params) - runner)) <= 1e-5
    assert np.max(np.abs(policies[2].act(obs, params) - both)) <= 1e-5
    assert np.max(np.abs(policies[0].act(obs, params) - load_member(own, FAMILY).act(obs, params))) <= 1e-5
    _evaluate_the_imported_committee(tmp_path / "out")


def _evaluate_the_imported_committee(committee: Path) -> None:
    """pacman-eval scores an imported committee (its ONNX members through onnxruntime) and refuses, by member, to
    fine-tune one that has no training state."""
    out = subprocess.run(
        [sys.executable, "-m", "pacman_ros.tools.evaluate", "--committee", str(committee), "--tasks", "vel_2.500",
         "--episodes", "1", "--json", "--no-progress"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    (task,) = json.loads(out.stdout)["tasks"]
    assert task["selected"] == 1 and len(task["member_returns"]) == 3 and task["covered"]
    refused = subprocess.run(
        [sys.executable, "-m", "pacman_ros.tools.evaluate", "--committee", str(committee), "--tasks", "vel_2.500",
         "--few-shot", "1", "--finetune-steps", "10", "--no-progress"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert refused.returncode == 2 and "member(s) 1, 2 have only an ONNX file" in refused.stderr, refused.stderr


def test_epsilon_from_single_tasks_must_be_given(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    export(actor(17), tmp_path / "a.onnx", 17)
    members = [{"onnx": "a.onnx", "input": "observation", "trained_for": [1.0]}]
    refused(write_spec(tmp_path / "m.yaml", members), tmp_path / "out", capsys, "epsilon", "single task")
    assert import_members.main([str(write_spec(tmp_path / "m.yaml", members, epsilon=0.4)), str(tmp_path / "o")]) == 0
    assert load_manifest(tmp_path / "o").epsilon == 0.4


def run(spec: Path, out: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    """pacman-import's exit code and what it said on stderr."""
    capsys.readouterr()
    code = import_members.main([str(spec), str(out)])
    return code, capsys.readouterr().err.strip()


def refused(spec: Path, out: Path, capsys: pytest.CaptureFixture[str], *words: object) -> str:
    """pacman-import on ``spec`` exits 2 with one line holding ``words``, and ``out`` does not appear."""
    code, line = run(spec, out, capsys)
    assert code == 2 and line.startswith("pacman-import: ") and "\n" not in line, line
    for word in words:
        assert str(word) in line, f"{word!r} not in: {line}"
    assert not out.exists()
    return line


class TwoInputs(torch.nn.Module):
    def __init__(self) -> None:
        super().__init__()
        self.net = actor(18)

    def forward(self, obs: torch.Tensor, task: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([obs, task], 1))


class Broadcasting(torch.nn.Module):
    """A specialist that broadcasts its task parameters and squares a term, as exporters write such code: Shape,
    Gather, Unsqueeze, Concat, Expand and Pow in the graph, beside an activation outside the old allow-list."""

    def __init__(self) -> None:
        super().__init__()
        self.net = actor(18)
        self.register_buffer("task", torch.tensor([[1.5]]))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        task = self.task.expand(obs.shape[0], 1)
        return torch.sin(self.net(torch.cat([obs, task], 1))) * torch.pow(obs[:, :6], 2).clamp(max=1.0)


class ThreeOutputs(torch.nn.Module):
    """Actions, a value and a log-probability, as Stable-Baselines3's documented PPO export returns them."""

    def __init__(self) -> None:
        super().__init__()
        self.net, self.value = actor(17), torch.nn.Linear(17, 1)

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        return self.net(obs), self.value(obs), -(obs**2).sum(1, keepdim=True)


def test_of_several_outputs_the_actions_are_kept_and_the_rest_pruned(tmp_path: Path) -> None:
    model = ThreeOutputs()
    export(model, tmp_path / "ppo.onnx", 17, outputs=["actions", "values", "log_prob"])
    export(model, tmp_path / "named.onnx", 17, outputs=["mu", "value", "logp"])
    members = [
        {"onnx": "ppo.onnx", "input": "observation", "trained_for": [[0.5]]},  # the one named like actions
        {"onnx": "named.onnx", "input": "observation", "output_name": "mu", "trained_for": [[2.0]]},
    ]
    assert import_members.main([str(write_spec(tmp_path / "m.yaml", members, epsilon=0.5)), str(tmp_path / "o")]) == 0
    obs = np.random.default_rng(2).normal(size=(4, 17))
    with torch.no_grad():
        expected = model(torch.tensor(obs, dtype=torch.float32))[0].numpy()
    for entry in load_manifest(tmp_path / "o").members:
        graph = onnx.load(str(tmp_path / "o" / entry.onnx)).graph
        assert len(graph.output) == 1 and "Pow" not in {n.op_type for n in graph.node}  # the log-prob's nodes: gone
        assert np.max(np.abs(load_listed_onnx(tmp_path / "o", entry, FAMILY).act(obs, np.zeros(1)) - expected)) < 1e-5


def one_op(op: str, **attributes: object) -> Callable[[Path], Path]:
    """A file whose action passes through one node of ``op``."""

    def make(path: Path) -> Path:
        node = helper.make_node(op, ["obs"], ["actions"], name=f"the_{op.lower()}", **attributes)
        graph = helper.make_graph(
            [node],
            op,
            [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["n", 17])],
            [helper.make_tensor_value_info("actions", TensorProto.FLOAT, ["n", 17])],
        )
        onnx.save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)]), str(path))
        return path

    return make


def custom_domain(path: Path) -> Path:
    graph = helper.make_graph(
        [helper.make_node("Scale", ["obs"], ["actions"], domain="com.example", name="theirs")],
        "custom",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["n", 17])],
        [helper.make_tensor_value_info("actions", TensorProto.FLOAT, ["n", 6])],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17), helper.make_opsetid("com.example", 1)])
    onnx.save(model, str(path))
    return path


def test_what_exporters_write_for_shapes_and_broadcasts_imports(tmp_path: Path) -> None:
    model = Broadcasting()
    export(model, tmp_path / "broadcast.onnx", 17)
    ops = {n.op_type for n in onnx.load(str(tmp_path / "broadcast.onnx")).graph.node}
    assert {"Shape", "Sin", "Pow"} <= ops, ops  # what the old allow-list of 18 ops refused
    member = {"onnx": "broadcast.onnx", "input": "observation", "trained_for": [[1.5]]}
    spec = write_spec(tmp_path / "members.yaml", [member], epsilon=0.25)
    assert import_members.main([str(spec), str(tmp_path / "out")]) == 0
    (entry,) = load_manifest(tmp_path / "out").members
    obs = np.random.default_rng(1).normal(size=(8, 17))
    with torch.no_grad():
        expected = model(torch.tensor(obs, dtype=torch.float32)).numpy()
    policy = load_listed_onnx(tmp_path / "out", entry, FAMILY)
    assert np.max(np.abs(policy.act(obs, np.zeros((8, 1))) - expected)) <= 1e-5


def integer_input(path: Path) -> Path:
    graph = helper.make_graph(
        [helper.make_node("Identity", ["obs"], ["actions"])],
        "ints",
        [helper.make_tensor_value_info("obs", TensorProto.INT64, ["n", 17])],
        [helper.make_tensor_value_info("actions", TensorProto.INT64, ["n", 17])],
    )
    onnx.save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)]), str(path))
    return path


BAD: list[tuple[str, Callable[[Path], Path], dict, tuple[str, ...]]] = [
    ("names", lambda p: export(actor(17), p, 17), {"input_name": "observation"}, ("'observation'", "['obs']")),
    ("output name", lambda p: export(actor(17), p, 17), {"output_name": "action"}, ("'action'", "['actions']")),
    (
        "which output",
        lambda p: export(ThreeOutputs(), p, 17, outputs=["mu", "value"]),
        {},
        ("'mu', 'value'", "output_name"),
    ),  # fmt: skip
    ("width", lambda p: export(actor(16), p, 16), {}, ("(n, 17)",)),
    ("conditioned width", lambda p: export(actor(17), p, 17), {"input": "observation+task_parameters"}, ("(n, 18)",)),
    ("actions", lambda p: export(actor(17, act_dim=5), p, 17), {}, ("(n, 6)",)),
    ("two inputs", lambda p: export(TwoInputs(), p, 17, 1), {}, ("one input", "'obs', 'task'")),
    ("integers", integer_input, {}, ("INT64", "float32 or float64")),
    ("random op", one_op("RandomNormalLike"), {}, ("RandomNormalLike", "'the_randomnormallike'", "random")),
    ("dropout", one_op("Dropout"), {}, ("Dropout", "eval mode")),
    (
        "control flow",
        one_op("If", then_branch=helper.make_graph([], "t", [], []), else_branch=helper.make_graph([], "e", [], [])),
        {},
        ("If", "control flow"),
    ),  # fmt: skip
    ("custom domain", custom_domain, {}, ("com.example.Scale", "'theirs'", "custom op")),
    ("not an operator", one_op("Teleport"), {}, ("Teleport", "not a standard ONNX operator")),
]


@pytest.mark.parametrize(("case", "make", "fields", "words"), BAD, ids=[b[0] for b in BAD])
def test_a_bad_foreign_file_is_refused(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    case: str,
    make: Callable[[Path], Path],
    fields: dict,
    words: tuple[str, ...],
) -> None:
    file = make(tmp_path / "policy.onnx")
    member = {"onnx": file.name, "input": "observation", "trained_for": [[0.5], [1.0]], **fields}
    refused(write_spec(tmp_path / "members.yaml", [member]), tmp_path / "out", capsys, file, *words)


def test_bad_members_files_are_refused(tmp_path: Path, committee: Path, capsys: pytest.CaptureFixture[str]) -> None:
    export(actor(17), tmp_path / "a.onnx", 17)
    own = checkpoint_path(committee, load_manifest(committee).members[0])
    out = tmp_path / "out"
    cases = [
        ([{"onnx": "a.onnx", "trained_for": [[1.0], [2.0]]}], {}, ("'input'",)),
        (
            [{"onnx": "a.onnx", "input": "observation", "trained_for": [1.0, 2.0]}],
            {},
            ("expects 1 parameter", "[[0.5], [0.8]]"),
        ),
        ([{"onnx": "a.onnx", "input": "observation", "trained_for": [[9.0]]}], {}, ("trained_for", "[0.0, 3.0]")),
        ([{"checkpoint": str(own), "input": "observation", "trained_for": [[1.0]]}], {}, ("a checkpoint takes",)),
        ([{"onnx": "missing.onnx", "input": "observation", "trained_for": [1.0]}], {"epsilon": 1}, ("does not exist",)),
        ([{"onnx": "a.onnx", "input": "observation", "normaliser": "a.onnx", "trained_for": [1.0]}], {}, ("'mean'",)),
    ]
    for members, top, words in cases:
        refused(write_spec(tmp_path / "members.yaml", members, **top), out, capsys, *words)
    out.mkdir()
    (out / "committee.yaml").write_text("format: x\n")
    members = [{"onnx": "a.onnx", "input": "observation", "trained_for": [[0.5], [1.0]]}]
    code, line = run(write_spec(tmp_path / "members.yaml", members), out, capsys)
    assert code == 2 and str(out) in line and "not an empty directory" in line, line
    assert [f.name for f in out.iterdir()] == ["committee.yaml"] and (
        out / "committee.yaml"
    ).read_text() == "format: x\n"


def test_tensors_kept_beside_the_file_are_read_into_the_member(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The dynamo exporter (torch >= 2.9's default) writes the weights to policy.onnx.data beside the graph: the
    import reads them into the member's one file; data named by a path, or lying outside that file, is refused."""
    model = actor(17)
    path = export(model, tmp_path / "policy.onnx", 17)
    graph = onnx.load(str(path))
    onnx.save_model(graph, str(path), save_as_external_data=True, location="policy.onnx.data", size_threshold=0)
    member = {"onnx": "policy.onnx", "input": "observation", "trained_for": [[0.5], [1.0]]}
    assert import_members.main([str(write_spec(tmp_path / "m.yaml", [member])), str(tmp_path / "o")]) == 0
    (entry,) = load_manifest(tmp_path / "o").members
    member_graph = onnx.load(str(tmp_path / "o" / entry.onnx), load_external_data=False).graph
    assert all(t.data_location == TensorProto.DEFAULT for t in member_graph.initializer)
    obs = np.random.default_rng(3).normal(size=(4, 17))
    with torch.no_grad():
        expected = model(torch.tensor(obs, dtype=torch.float32)).numpy()
    assert np.max(np.abs(load_listed_onnx(tmp_path / "o", entry, FAMILY).act(obs, np.zeros(1)) - expected)) <= 1e-5

    def relocated(location: str) -> Path:
        edited = onnx.load(str(path), load_external_data=False)
        for tensor in edited.graph.initializer:
            for e in tensor.external_data:
                if e.key == "location":
                    e.value = location
        onnx.save_model(edited, str(path))
        return write_spec(tmp_path / "m.yaml", [member])

    refused(relocated("../policy.onnx.data"), tmp_path / "x", capsys, "'../policy.onnx.data'", "without a path")
    (tmp_path / "short.data").write_bytes(b"\0" * 8)
    refused(relocated("short.data"), tmp_path / "x", capsys, "lie outside", "short.data")


def test_a_normaliser_of_the_wrong_width_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    export(actor(17), tmp_path / "a.onnx", 17)
    np.savez(tmp_path / "stats.npz", mean=np.zeros(16), std=np.ones(16))
    members = [{"onnx": "a.onnx", "input": "observation", "normaliser": "stats.npz", "trained_for": [[0.5], [1.0]]}]
    refused(write_spec(tmp_path / "m.yaml", members), tmp_path / "out", capsys, "must each hold 17 numbers", "(16,)")
