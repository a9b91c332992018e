"""ONNX members: a member checkpoint as one ONNX graph, and the checks before onnxruntime runs one.

The graph is built with the onnx helper API straight from the checkpoint's float32 weights, computed in
float64 as Policy.act does, so the two backends agree to rounding:

    observation (n, obs_dim), task_parameters (n, param_dim)    float64 inputs, in that order
    x = Concat((observation - obs_mean) / obs_std, (task_parameters - param_mean) / param_std)
    x = Relu(x @ W_i + b_i) for every hidden layer
    action = Tanh(x @ W_mean + b_mean) * (high - low) / 2 + (high + low) / 2     the one output, float64

The model's metadata holds one key, "pacman_onnx", a JSON object: format "pacman-onnx/1", the member's
CheckpointMeta (family, dimensions, normalisation, action bounds), the input and output names in order,
and source_sha256, the sha256 of the safetensors file the graph was built from. Loading refuses, with a
reason, anything else: a truncated or foreign file, a contract that is missing or does not match the
family or the checkpoint, ops outside ALLOWED_OPS, subgraphs, functions, external tensor data (which
would read other files) and a file whose sha256 differs from the one the manifest lists.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import onnx
import onnxruntime
from google.protobuf.message import DecodeError
from onnx import TensorProto, helper, numpy_helper

from pacman_ros.committee.directory import sha256_bytes
from pacman_ros.policy.checkpoint import CheckpointError, CheckpointMeta, read_member_file
from pacman_ros.policy.inference import batch_inputs
from pacman_ros.tasks.family import TaskFamily

FORMAT = "pacman-onnx/1"
METADATA_KEY = "pacman_onnx"
INPUTS = ("observation", "task_parameters")
OUTPUT = "action"
OPSET = 17
IR_VERSION = 8  # what opset 17 needs; onnxruntime 1.31 reads it
ALLOWED_OPS = frozenset({"MatMul", "Add", "Relu", "Tanh", "Mul", "Sub", "Div", "Concat"})
MAX_ONNX_BYTES = 1 << 30  # as for checkpoints: far above any member


class OnnxMemberError(CheckpointError):
    """An ONNX member that is missing, truncated, foreign, lies about its contract or uses ops it may not."""


def build_onnx(meta: CheckpointMeta, tensors: Mapping[str, np.ndarray], source_sha256: str) -> bytes:
    """The serialized ONNX model of a validated checkpoint (from read_checkpoint)."""
    consts: list[TensorProto] = []

    def const(name: str, value: Any) -> str:
        consts.append(numpy_helper.from_array(np.asarray(value, dtype=np.float64), name))
        return name

    low, high = np.array(meta.action_low), np.array(meta.action_high)
    nodes = [
        helper.make_node("Sub", [INPUTS[0], const("obs_mean", meta.obs_mean)], ["obs_centred"]),
        helper.make_node("Div", ["obs_centred", const("obs_std", meta.obs_std)], ["obs_norm"]),
        helper.make_node("Sub", [INPUTS[1], const("param_mean", meta.param_mean)], ["param_centred"]),
        helper.make_node("Div", ["param_centred", const("param_std", meta.param_std)], ["param_norm"]),
        helper.make_node("Concat", ["obs_norm", "param_norm"], ["h0"], axis=1),
    ]
    x = "h0"
    layers = [(f"actor.hidden.{i}", True) for i in range(len(meta.hidden))] + [("actor.mean", False)]
    for i, (name, relu) in enumerate(layers):
        w, b = const(f"{name}.weight", tensors[f"{name}.weight"]), const(f"{name}.bias", tensors[f"{name}.bias"])
        nodes.append(helper.make_node("MatMul", [x, w], [f"{name}.matmul"]))
        nodes.append(helper.make_node("Add", [f"{name}.matmul", b], [f"{name}.out"]))
        x = f"{name}.out"
        if relu:
            nodes.append(helper.make_node("Relu", [x], [f"h{i + 1}"]))
            x = f"h{i + 1}"
    nodes += [
        helper.make_node("Tanh", [x], ["squashed"]),
        helper.make_node("Mul", ["squashed", const("action_scale", (high - low) / 2)], ["scaled"]),
        helper.make_node("Add", ["scaled", const("action_offset", (high + low) / 2)], [OUTPUT]),
    ]
    graph = helper.make_graph(
        nodes,
        f"pacman_member_{meta.family}",
        [
            helper.make_tensor_value_info(INPUTS[0], TensorProto.DOUBLE, ["n", meta.obs_dim]),
            helper.make_tensor_value_info(INPUTS[1], TensorProto.DOUBLE, ["n", meta.param_dim]),
        ],
        [helper.make_tensor_value_info(OUTPUT, TensorProto.DOUBLE, ["n", meta.act_dim])],
        initializer=consts,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)], producer_name="pacman-export")
    model.ir_version = IR_VERSION
    contract = {
        "format": FORMAT,
        "meta": meta.to_dict(),
        "inputs": list(INPUTS),
        "output": OUTPUT,
        "source_sha256": source_sha256,
    }
    helper.set_model_props(model, {METADATA_KEY: json.dumps(contract, sort_keys=True, allow_nan=False)})
    onnx.checker.check_model(model, full_check=True)
    return model.SerializeToString(deterministic=True)


class OnnxPolicy:
    """A member run by onnxruntime on one CPU thread; the same act() interface as Policy."""

    def __init__(self, meta: CheckpointMeta, data: bytes, sha256: str, source_sha256: str) -> None:
        self.meta = meta
        self.sha256 = sha256  # of the ONNX file
        self.source_sha256 = source_sha256
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = 1  # a node must not spread over the cores
        self._session = onnxruntime.InferenceSession(data, options, providers=["CPUExecutionProvider"])

    def act(self, obs: np.ndarray, params: np.ndarray) -> np.ndarray:
        """obs (obs_dim,) or (n, obs_dim); params (param_dim,) or (n, param_dim) -> action(s), float64."""
        obs2, params2, single = batch_inputs(self.meta, obs, params)
        feeds = {INPUTS[0]: np.ascontiguousarray(obs2), INPUTS[1]: np.ascontiguousarray(params2)}
        action = self._session.run([OUTPUT], feeds)[0]
        return action[0] if single else action


def load_onnx_member(
    path: str | Path, family: TaskFamily, *, sha256: str | None = None, source_sha256: str | None = None
) -> OnnxPolicy:
    """Read and check an ONNX member against ``family``, and against the manifest's hashes where given:
    ``sha256`` of the ONNX file, ``source_sha256`` of the checkpoint it must have been built from."""
    path = Path(path)
    where = str(path)
    data = read_member_file(path, "member ONNX", MAX_ONNX_BYTES, OnnxMemberError)
    digest = sha256_bytes(data)
    if sha256 is not None and digest != sha256:
        raise OnnxMemberError(
            f"{where}: sha256 mismatch: the manifest holds {sha256}, the file has {digest} "
            "(it changed after export, or is corrupt)"
        )
    try:
        model = onnx.load_model_from_string(data)
    except (DecodeError, ValueError, RuntimeError) as err:
        raise OnnxMemberError(f"{where}: not an ONNX model (truncated or foreign: {err})") from None
    meta, contract = _contract(model, where)
    _check_graph(model, meta, where)
    if source_sha256 is not None and contract["source_sha256"] != source_sha256:
        raise OnnxMemberError(
            f"{where}: source sha256 mismatch: the manifest holds {source_sha256} for the member's checkpoint, "
            f"the file was built from one with {contract['source_sha256']} (re-run pacman-export --onnx)"
        )
    for name, want in (
        ("family", family.name),
        ("obs_dim", family.obs_dim),
        ("act_dim", family.action_dim),
        ("param_dim", family.param_dim),
    ):
        if getattr(meta, name) != want:
            raise OnnxMemberError(f"{where}: contract {name} is {getattr(meta, name)!r}, expected {want!r}")
    try:
        return OnnxPolicy(meta, data, digest, contract["source_sha256"])
    except Exception as err:  # onnxruntime raises its own types on a graph it cannot run
        raise OnnxMemberError(f"{where}: onnxruntime cannot run it: {err}") from None


def _contract(model: onnx.ModelProto, where: str) -> tuple[CheckpointMeta, dict]:
    """The I/O contract in the model's metadata, validated field by field."""
    props = {p.key: p.value for p in model.metadata_props}
    if METADATA_KEY not in props:
        raise OnnxMemberError(f"{where}: not a pacman ONNX member (no {METADATA_KEY!r} in the model metadata)")
    try:
        contract = json.loads(props[METADATA_KEY])
    except json.JSONDecodeError:
        raise OnnxMemberError(f"{where}: model metadata {METADATA_KEY!r} is not valid JSON") from None
    if not isinstance(contract, dict) or contract.get("format") != FORMAT:
        raise OnnxMemberError(f"{where}: contract 'format' must be {FORMAT!r}")
    expected = {"format", "meta", "inputs", "output", "source_sha256"}
    if set(contract) != expected:
        raise OnnxMemberError(f"{where}: contract fields wrong: expected {sorted(expected)}, got {sorted(contract)}")
    if contract["inputs"] != list(INPUTS) or contract["output"] != OUTPUT:
        raise OnnxMemberError(
            f"{where}: contract inputs {contract['inputs']!r} -> {contract['output']!r}, expected "
            f"{list(INPUTS)!r} -> {OUTPUT!r}"
        )
    digest = contract["source_sha256"]
    if not isinstance(digest, str) or len(digest) != 64 or any(c not in "0123456789abcdef" for c in digest):
        raise OnnxMemberError(f"{where}: contract source_sha256 must be 64 lowercase hex digits")
    try:
        meta = CheckpointMeta.from_dict(contract["meta"], where)
    except CheckpointError as err:
        raise OnnxMemberError(f"{err} (in the ONNX contract)") from None
    return meta, contract


def _check_graph(model: onnx.ModelProto, meta: CheckpointMeta, where: str) -> None:
    """Only the ops a member needs, no functions or subgraphs, no external data, the contract's I/O."""
    if model.functions:
        raise OnnxMemberError(f"{where}: model functions are not allowed")
    opsets = {o.domain: o.version for o in model.opset_import}
    if set(opsets) - {"", "ai.onnx"}:
        raise OnnxMemberError(f"{where}: op domains outside the standard one: {sorted(set(opsets) - {'', 'ai.onnx'})}")
    graph = model.graph
    for node in graph.node:
        if node.domain not in ("", "ai.onnx") or node.op_type not in ALLOWED_OPS:
            raise OnnxMemberError(
                f"{where}: op {node.domain + '.' if node.domain else ''}{node.op_type} (node {node.name!r}) is "
                f"outside the allow-list {sorted(ALLOWED_OPS)}"
            )
        if any(a.type in (onnx.AttributeProto.GRAPH, onnx.AttributeProto.GRAPHS) for a in node.attribute):
            raise OnnxMemberError(f"{where}: node {node.name!r} holds a subgraph")
    for tensor in graph.initializer:
        if tensor.data_location == TensorProto.EXTERNAL:
            raise OnnxMemberError(
                f"{where}: initializer {tensor.name!r} uses external data (it would read other files)"
            )

    def signature(values: Any) -> list[tuple[str, int, list[int | str]]]:
        return [
            (v.name, v.type.tensor_type.elem_type, [d.dim_value or d.dim_param for d in v.type.tensor_type.shape.dim])
            for v in values
        ]

    want_in = [(INPUTS[0], TensorProto.DOUBLE, [meta.obs_dim]), (INPUTS[1], TensorProto.DOUBLE, [meta.param_dim])]
    got_in = [(name, kind, dims[1:]) for name, kind, dims in signature(graph.input)]
    got_out = [(name, kind, dims[1:]) for name, kind, dims in signature(graph.output)]
    if got_in != want_in or got_out != [(OUTPUT, TensorProto.DOUBLE, [meta.act_dim])]:
        raise OnnxMemberError(
            f"{where}: graph inputs/outputs {got_in} -> {got_out} do not match the contract "
            f"({INPUTS[0]}: float64 (n, {meta.obs_dim}), {INPUTS[1]}: float64 (n, {meta.param_dim}) -> "
            f"{OUTPUT}: float64 (n, {meta.act_dim}))"
        )
    try:
        onnx.checker.check_model(model)
    except onnx.checker.ValidationError as err:
        raise OnnxMemberError(f"{where}: not a valid ONNX model: {str(err).splitlines()[0]}") from None
