"""Bad ONNX members through load_onnx_member: each is refused with a reason naming the file, as bad
safetensors are (test_bad_checkpoints.py): truncated or foreign bytes, a contract that lies or does not
match (a recurrent state's too), a file of the first format (the second still loads), a sha256 that differs from
the manifest's, ops the op policy refuses, external data (foreign files at import: tests/policy/)."""

from __future__ import annotations

import hashlib
import json
import shutil
from collections.abc import Callable
from pathlib import Path

import onnx
import pytest
from onnx import helper

from pacman_ros.policy.checkpoint import read_checkpoint
from pacman_ros.policy.onnx_member import METADATA_KEY, OnnxMemberError, build_onnx, load_onnx_member
from pacman_ros.rl.ensemble_checkpoint import init_policy_checkpoint
from pacman_ros.tasks.registry import get_family

FAMILY = get_family("halfcheetah_vel")


@pytest.fixture()
def good(tmp_path: Path) -> tuple[Path, str]:
    """A valid ONNX member and the sha256 of the checkpoint it was built from."""
    source = init_policy_checkpoint(
        tmp_path / "m.safetensors", family=FAMILY.name, obs_dim=17, act_dim=6, param_dim=1, seed=1, hidden=(16, 16)
    )
    meta, tensors, sha = read_checkpoint(source)
    path = tmp_path / "m.onnx"
    path.write_bytes(build_onnx(meta, tensors, sha))
    return path, sha


def refused(path: Path, *words: str, **expect: str) -> None:
    with pytest.raises(OnnxMemberError) as caught:
        load_onnx_member(path, FAMILY, **expect)  # type: ignore[arg-type]
    message = str(caught.value)
    assert str(path) in message, message
    for word in words:
        assert word in message, f"{word!r} not in: {message}"


def edited(path: Path, change: Callable[[onnx.ModelProto], None]) -> Path:
    model = onnx.load(str(path))
    change(model)
    path.write_bytes(model.SerializeToString())
    return path


def contract_edit(**fields: object) -> Callable[[onnx.ModelProto], None]:
    def change(model: onnx.ModelProto) -> None:
        prop = next(p for p in model.metadata_props if p.key == METADATA_KEY)
        doc = json.loads(prop.value)
        for key, value in fields.items():
            doc[key] = value
        prop.value = json.dumps(doc)

    return change


def test_the_good_member_loads(good: tuple[Path, str]) -> None:
    path, sha = good
    policy = load_onnx_member(path, FAMILY, sha256=hashlib.sha256(path.read_bytes()).hexdigest(), source_sha256=sha)
    assert policy.act([0.0] * 17, [1.0]).shape == (6,)


@pytest.mark.parametrize("keep", [0.0, 0.01, 0.3, 0.7, 0.99])
def test_truncated_files_are_refused(good: tuple[Path, str], keep: float) -> None:
    path, _ = good
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])
    refused(path, "empty" if keep == 0 else "")


def test_missing_and_foreign_files_are_refused(good: tuple[Path, str], tmp_path: Path) -> None:
    refused(tmp_path / "nope.onnx", "does not exist")
    (tmp_path / "foreign.onnx").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 8)
    refused(tmp_path / "foreign.onnx")
    refused(tmp_path, "directory")


def test_a_hash_mismatch_with_the_manifest_is_refused(good: tuple[Path, str]) -> None:
    path, sha = good
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    refused(path, f"sha256 mismatch: the manifest holds {'0' * 64}, the file has {digest}", sha256="0" * 64)
    manifest_first = (
        f"the manifest holds {'1' * 64} for the member's checkpoint, the file was built from one with {sha}"
    )
    refused(path, "source sha256 mismatch", manifest_first, source_sha256="1" * 64)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        (lambda m: m.ClearField("metadata_props"), ("no 'pacman_onnx'",)),
        (contract_edit(format="pacman-onnx/0"), ("format",)),
        (contract_edit(format="pacman-onnx/1"), ("'pacman-onnx/1' (two float64 inputs) is no longer loaded", "re-run")),
        (contract_edit(family="humanoid_dir"), ("contract family is 'humanoid_dir', expected 'halfcheetah_vel'",)),
        (contract_edit(obs_dim=18), ("do not match the contract", "(n, 19)")),
        (contract_edit(input="task_parameters"), ("do not match the contract",)),
        (contract_edit(dtype="float64"), ("do not match the contract", "float64")),
        (contract_edit(takes="everything"), ("takes",)),
        (contract_edit(source_sha256="xyz"), ("source_sha256",)),
        (contract_edit(extra=1), ("contract fields wrong",)),
        (contract_edit(state=[{"input": "h_in"}]), ("contract state must be a list of {input, output, shape}",)),
        (contract_edit(state=[{"input": "h", "output": "h2", "shape": [1, 0]}]), ("contract state",)),
        (contract_edit(state=[{"input": "h", "output": "h2", "shape": [1, 4]}]), ("do not match", "h -> h2")),
        (contract_edit(control_period_s=0), ("control_period_s must be null or a number of seconds > 0",)),
    ],
)
def test_a_wrong_contract_is_refused(good: tuple[Path, str], change: Callable, words: tuple[str, ...]) -> None:
    path, _ = good
    refused(edited(path, change), *words)


def test_a_member_of_the_second_format_still_loads(good: tuple[Path, str]) -> None:
    """pacman-onnx/2 had no recurrent state and no control period: such a file loads as a feed-forward member."""
    path, _ = good

    def second(model: onnx.ModelProto) -> None:
        prop = next(p for p in model.metadata_props if p.key == METADATA_KEY)
        doc = json.loads(prop.value)
        del doc["state"], doc["control_period_s"]
        prop.value = json.dumps({**doc, "format": "pacman-onnx/2"})

    policy = load_onnx_member(edited(path, second), FAMILY)
    assert not policy.recurrent and policy.meta.control_period_s is None and policy.act([0.0] * 17, [1.0]).shape == (6,)
    refused(edited(path, contract_edit(state=[])), "contract fields wrong")  # /2 has no state field


def test_graph_io_that_differs_from_the_contract_is_refused(good: tuple[Path, str]) -> None:
    path, _ = good
    refused(edited(path, lambda m: setattr(m.graph.input[0], "name", "obs")), "do not match the contract")


def test_random_and_control_flow_ops_are_refused_by_the_op_policy(good: tuple[Path, str]) -> None:
    path, _ = good

    def appending(op: str, **attributes: object) -> Callable[[onnx.ModelProto], None]:
        def edit(model: onnx.ModelProto) -> None:
            model.graph.node[-1].output[0] = "pre_action"
            model.graph.node.append(helper.make_node(op, ["pre_action"], ["action"], name="sneaky", **attributes))

        return edit

    def copy(name: str) -> Path:
        return Path(shutil.copy(path, path.with_name(name)))

    refused(edited(copy("random.onnx"), appending("RandomUniformLike")), "RandomUniformLike", "'sneaky'", "random")
    branch = helper.make_graph([], "branch", [], [])
    refused(edited(copy("if.onnx"), appending("If", then_branch=branch, else_branch=branch)), "If", "control flow")
    sin = edited(copy("sin.onnx"), appending("Sin"))
    assert load_onnx_member(sin, FAMILY).meta.family == FAMILY.name  # a deterministic op passes


def test_custom_domain_ops_are_refused(good: tuple[Path, str]) -> None:
    path, _ = good

    def custom(model: onnx.ModelProto) -> None:
        model.opset_import.append(helper.make_opsetid("com.evil", 1))
        model.graph.node[-1].domain = "com.evil"

    refused(edited(path, custom), "com.evil")


def test_external_tensor_data_is_refused(good: tuple[Path, str]) -> None:
    path, _ = good

    def external(model: onnx.ModelProto) -> None:
        tensor = model.graph.initializer[0]
        tensor.ClearField("raw_data")
        tensor.data_location = onnx.TensorProto.EXTERNAL
        entry = tensor.external_data.add()
        entry.key, entry.value = "location", "/etc/passwd"

    refused(edited(path, external), "external data")
