"""ONNX members: a member as one ONNX graph in the layout other tools export, and the checks before onnxruntime
runs one.

The layout is the common one (Stable-Baselines3, Isaac Lab, ``torch.onnx.export`` of an actor): one input of
shape (n, width) and one output of actions (n, act_dim), both float32 (float64 allowed), the batch dimension
symbolic or a fixed 1. The input is either the observation alone (``takes: observation``, a specialist, as most
exported policies are) or the observation followed by the task parameters (``takes: observation+task_parameters``,
as the project's own members). A normaliser lives inside the graph. pacman-export builds such a graph from a
member checkpoint (``build_onnx``); pacman-import adopts a foreign one (``adopt_onnx``).

A recurrent member (RSL-RL's and Isaac Lab's LSTM or GRU export: inputs obs, h_in, c_in; outputs actions, h_out,
c_out) has state inputs beside the observation, each paired with the output that gives its next value, their
shapes fixed by the file. ``OnnxPolicy.act`` feeds the state back step after step; ``reset_state`` puts it to
zeros (an episode's start, a member switch, a swap: the policy node decides when), ``rewind`` to what it was
before the last step (an observation sent again is answered from the same state).

The model's metadata holds one key, "pacman_onnx", a JSON object (the contract): format "pacman-onnx/3", the
family and its sizes, what the input takes, the input and output names, the element type, the recurrent state
pairs (``state``: input, output, shape), the control period the policy was trained at (``control_period_s``, or
null where unknown) and where the graph came from (``source``: pacman-export or pacman-import, ``source_sha256``:
the sha256 of the checkpoint or foreign file it was built from). Files of "pacman-onnx/2" (no state, no control
period) still load. Loading refuses, with a reason naming the file, anything else: a truncated or foreign
file, a contract that is missing or does not match the family or the graph, ops the op policy refuses, subgraphs,
functions, external tensor data (which would read other files) and a file whose sha256 differs from the one the
manifest lists. The op policy (REFUSED_OPS): any deterministic operator of the standard domain; control flow,
random ops and custom domains are refused by name. The first format, "pacman-onnx/1" (two float64 inputs), is
refused with how to re-export.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import onnx
import onnxruntime
from google.protobuf.message import DecodeError
from onnx import TensorProto, helper, numpy_helper

from pacman_ros.committee.directory import onnx_path, sha256_bytes
from pacman_ros.committee.manifest import MemberEntry
from pacman_ros.policy.checkpoint import CheckpointError, CheckpointMeta, read_member_file
from pacman_ros.policy.inference import batch_inputs
from pacman_ros.tasks.family import TaskFamily

FORMAT = "pacman-onnx/3"
FORMAT_2 = "pacman-onnx/2"  # still loaded: no recurrent state, no control period
OLD_FORMAT = "pacman-onnx/1"
METADATA_KEY = "pacman_onnx"
INPUT = "observation"  # the names pacman-export gives; an adopted graph keeps its own
OUTPUT = "action"
OBSERVATION, CONDITIONED = "observation", "observation+task_parameters"
TAKES = (OBSERVATION, CONDITIONED)
DTYPES = {"float32": TensorProto.FLOAT, "float64": TensorProto.DOUBLE}
SOURCES = ("pacman-export", "pacman-import")
OPSET = 17
IR_VERSION = 8  # what opset 17 needs; onnxruntime 1.31 reads it
# The op policy: any operator of the standard ONNX domain that computes the same answer from the same input and
# holds no graph of its own. An exporter's shape plumbing (Shape, Gather, Unsqueeze, Reshape, Expand, Slice, Cast,
# ConstantOfShape, ...) and any activation pass; these do not, each for the reason given.
REFUSED_OPS = {
    **dict.fromkeys(("If", "Loop", "Scan", "SequenceMap"), "control flow (a policy step must be one fixed graph)"),
    **dict.fromkeys(
        ("RandomNormal", "RandomNormalLike", "RandomUniform", "RandomUniformLike", "Multinomial", "Bernoulli"),
        "random (the same observation must give the same action)",
    ),
    "Dropout": "random in training mode (export the policy in eval mode, which drops it)",
}
MAX_ONNX_BYTES = 1 << 30  # as for checkpoints: far above any member
MAX_STATE_VALUES = 1 << 20  # numbers in one recurrent state tensor: far above any policy's (an LSTM of 256: 256)
CONTROL_PERIOD_KEY = "control_period_s"  # also a plain metadata entry, for tools that read the file's metadata
_CONTRACT_KEYS_2 = {
    "format",
    "family",
    "obs_dim",
    "act_dim",
    "param_dim",
    "takes",
    "input",
    "output",
    "dtype",
    "source",
    "source_sha256",
}
_CONTRACT_KEYS = _CONTRACT_KEYS_2 | {"state", CONTROL_PERIOD_KEY}


class OnnxMemberError(CheckpointError):
    """An ONNX member that is missing, truncated, foreign, lies about its contract or uses ops it may not."""


@dataclass(frozen=True)
class StatePair:
    """One recurrent state: the input it is fed through, the output that gives its next value, its fixed shape."""

    input: str
    output: str
    shape: tuple[int, ...]


@dataclass(frozen=True)
class OnnxContract:
    """What an ONNX member's graph takes and gives, as its metadata states it."""

    family: str
    obs_dim: int
    act_dim: int
    param_dim: int
    takes: str  # OBSERVATION or CONDITIONED
    input: str  # the graph's one input
    output: str  # the graph's one output: the actions
    dtype: str  # "float32" or "float64", of both
    source: str  # "pacman-export" or "pacman-import"
    source_sha256: str  # of the checkpoint or foreign file the graph was built from
    state: tuple[StatePair, ...] = ()  # recurrent state pairs; none for a feed-forward member
    control_period_s: float | None = None  # seconds per step the policy was trained at; None: unknown

    @property
    def width(self) -> int:
        """Columns of the input: the observation, and the task parameters where the member takes them."""
        return self.obs_dim + (self.param_dim if self.takes == CONDITIONED else 0)


def build_onnx(
    meta: CheckpointMeta,
    tensors: Mapping[str, np.ndarray],
    source_sha256: str,
    dtype: str = "float32",
    control_period_s: float | None = None,
) -> bytes:
    """The serialized ONNX model of a validated checkpoint (from read_checkpoint), computing in ``dtype``, with
    the committee's control period in its metadata where known:

    x = (input - mean) / std            input: the observation followed by the task parameters
    x = Relu(x @ W_i + b_i)             for every hidden layer
    action = Tanh(x @ W_mean + b_mean) * (high - low) / 2 + (high + low) / 2
    """
    np_dtype = np.dtype(dtype)
    consts: list[TensorProto] = []

    def const(name: str, value: Any) -> str:
        consts.append(numpy_helper.from_array(np.asarray(value, dtype=np_dtype), name))
        return name

    low, high = np.array(meta.action_low), np.array(meta.action_high)
    mean, std = np.array(meta.obs_mean + meta.param_mean), np.array(meta.obs_std + meta.param_std)
    nodes = [
        helper.make_node("Sub", [INPUT, const("input_mean", mean)], ["input_centred"]),
        helper.make_node("Div", ["input_centred", const("input_std", std)], ["h0"]),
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
    element = DTYPES[dtype]
    graph = helper.make_graph(
        nodes,
        f"pacman_member_{meta.family}",
        [helper.make_tensor_value_info(INPUT, element, ["n", meta.obs_dim + meta.param_dim])],
        [helper.make_tensor_value_info(OUTPUT, element, ["n", meta.act_dim])],
        initializer=consts,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)], producer_name="pacman-export")
    model.ir_version = IR_VERSION
    contract = OnnxContract(
        meta.family,
        meta.obs_dim,
        meta.act_dim,
        meta.param_dim,
        CONDITIONED,
        INPUT,
        OUTPUT,
        dtype,
        SOURCES[0],
        source_sha256,
        control_period_s=control_period_s,
    )
    _set_contract(model, contract)
    onnx.checker.check_model(model, full_check=True)
    return model.SerializeToString(deterministic=True)


def adopt_onnx(
    data: bytes,
    where: str,
    family: TaskFamily,
    takes: str,
    *,
    normaliser: tuple[np.ndarray, np.ndarray] | None = None,
    input_name: str | None = None,
    output_name: str | None = None,
    state: Mapping[str, str] | None = None,
    control_period_s: float | None = None,
    source_sha256: str | None = None,
) -> bytes:
    """A foreign ONNX actor (the bytes of file ``where``) as a member of ``family``: checked (one float input of
    the family's width for ``takes``, the output of its actions, named as given where given, ops the op policy
    accepts), with a normaliser ((mean, std) over the input) put in front where given, and the contract in its
    metadata. Every other input must be a recurrent state paired with an output: by ``state`` (input -> output)
    or by name (h_in -> h_out, c_in -> c_out, state_in -> state_out), its shape fixed by the file. Of several
    outputs (SB3's PPO gives actions, values and log-probabilities) the actions and the state are kept and the rest
    pruned. ``source_sha256``: of the file the bytes came from, where they are a conversion (default: theirs).
    OnnxMemberError naming ``where`` for anything else."""
    if takes not in TAKES:
        raise OnnxMemberError(f"{where}: 'input' must be one of {', '.join(TAKES)}; got {takes!r}")
    model = _parse(data, where)
    _check_ops(model, where)
    graph = model.graph
    names = [i.name for i in graph.input if i.name not in {t.name for t in graph.initializer}]
    outs = [o.name for o in graph.output]
    if input_name is not None and input_name not in names:
        raise OnnxMemberError(f"{where}: expected the graph's input to be named {input_name!r}; its inputs are {names}")
    pairs = _state_pairs(names, outs, input_name, state or {}, where)
    observation = _observation_input(names, pairs, input_name, takes, where)
    chosen = _action_output([o for o in outs if o not in pairs.values()], output_name, where)
    if len(outs) > 1 + len(pairs):
        _keep_only_outputs(graph, {chosen, *pairs.values()})
    dtypes: dict[int, str] = {kind: name for name, kind in DTYPES.items()}
    element = int(_value(graph.input, observation).type.tensor_type.elem_type)
    if element not in dtypes:
        raise OnnxMemberError(
            f"{where}: input {observation!r} is {TensorProto.DataType.Name(element)}: expected float32 or float64"
        )
    contract = OnnxContract(
        family.name,
        family.obs_dim,
        family.action_dim,
        family.param_dim,
        takes,
        observation,
        chosen,
        dtypes[element],
        SOURCES[1],
        source_sha256 or sha256_bytes(data),
        state=tuple(_state_pair(graph, i, o, element, where) for i, o in pairs.items()),
        control_period_s=control_period_s,
    )
    _check_io(graph, contract, where)
    if normaliser is not None:
        _prepend_normaliser(model, contract, *normaliser, where)
    _set_contract(model, contract)
    out = model.SerializeToString(deterministic=True)
    load_onnx_bytes(out, where, family)  # the checks and the session a policy node will run
    return out


def with_control_period(data: bytes, control_period_s: float | None) -> bytes:
    """A member's bytes (already checked) with ``control_period_s`` in its contract."""
    model = onnx.load_model_from_string(data)
    contract = _contract(model, "member")
    _set_contract(model, replace(contract, control_period_s=control_period_s))
    return model.SerializeToString(deterministic=True)


def state_partner(name: str) -> str | None:
    """The output a recurrent state input pairs with by name, its one token "in" made "out": h_in -> h_out,
    hidden_in_0 -> hidden_out_0, in.state -> out.state (None: no such token; "input" is not one)."""
    tokens = re.split(r"([_.\-])", name)
    hits = [i for i, t in enumerate(tokens) if t.lower() == "in"]
    if len(hits) != 1:
        return None
    t = tokens[hits[0]]
    tokens[hits[0]] = "OUT" if t == "IN" else "Out" if t == "In" else "out"
    return "".join(tokens)


def _state_pairs(
    inputs: list[str], outs: list[str], input_name: str | None, given: Mapping[str, str], where: str
) -> dict[str, str]:
    """The recurrent state pairs (input -> output): ``given`` (the members file's ``state``), then by name."""
    for name, partner in given.items():
        if name not in inputs or name == input_name:
            raise OnnxMemberError(
                f"{where}: state input {name!r} is not a state input of the graph; its inputs are {inputs}"
            )
        if partner not in outs:
            raise OnnxMemberError(
                f"{where}: state output {partner!r} (of {name!r}) is not an output; its outputs are {outs}"
            )
    pairs = dict(given)
    for name in inputs:
        named = state_partner(name)
        if name != input_name and name not in pairs and named in outs and named not in pairs.values():
            pairs[name] = str(named)
    taken = list(pairs.values())
    if len(set(taken)) != len(taken):
        raise OnnxMemberError(f"{where}: two state inputs pair with one output: {pairs}")
    return pairs


def _observation_input(
    inputs: list[str], pairs: Mapping[str, str], input_name: str | None, takes: str, where: str
) -> str:
    """The observation's input: ``input_name``, else the one input that is no recurrent state."""
    rest = [n for n in inputs if n not in pairs and n != input_name]
    if input_name is not None:
        if rest:
            raise OnnxMemberError(
                f"{where}: input {rest[0]!r} is neither the observation ({input_name!r}) nor a recurrent state: no "
                f"output pairs with it by name (as h_in -> h_out); name its output with state: {{{rest[0]}: ...}}"
            )
        return input_name
    if len(rest) != 1:
        takes_what = f"the observation{'' if takes == OBSERVATION else ' and task parameters'}"
        raise OnnxMemberError(
            f"{where}: expected one input ({takes_what}) beside recurrent state inputs paired with outputs "
            f"(h_in -> h_out); the graph has inputs {inputs}{f', state pairs {dict(pairs)}' if pairs else ''}: name "
            "the observation with input_name and each state with state: {input: output}"
        )
    return rest[0]


def _value(values: Any, name: str) -> onnx.ValueInfoProto:
    return next(v for v in values if v.name == name)


def _dims(value: onnx.ValueInfoProto) -> list[int | str]:
    return [d.dim_value or d.dim_param or "?" for d in value.type.tensor_type.shape.dim]


def _state_pair(graph: onnx.GraphProto, name: str, output: str, element: int, where: str) -> StatePair:
    """The pair ``name`` -> ``output``, its shape fixed by the file and its element type the observation's."""
    value = _value(graph.input, name)
    t = value.type.tensor_type
    dims = _dims(value)
    if not t.HasField("shape") or not all(isinstance(d, int) and d > 0 for d in dims):
        raise OnnxMemberError(
            f"{where}: state input {name!r} has shape {dims}, not fixed by the file: a recurrent state's every "
            "dimension must be a number (export with a fixed batch of 1, no dynamic_axes on the state)"
        )
    if t.elem_type != element:
        raise OnnxMemberError(
            f"{where}: state input {name!r} is {TensorProto.DataType.Name(t.elem_type)}, the observation "
            f"{TensorProto.DataType.Name(element)}: expected one element type"
        )
    shape = tuple(int(d) for d in dims)
    if int(np.prod(shape)) > MAX_STATE_VALUES:
        raise OnnxMemberError(f"{where}: state input {name!r} of shape {shape} holds over {MAX_STATE_VALUES} values")
    return StatePair(name, output, shape)


def inline_external_data(data: bytes, where: str, directory: Path) -> bytes:
    """A foreign file whose tensors lie in a file beside it (the dynamo exporter writes policy.onnx.data) as one
    file: each such tensor's bytes read from ``directory``, by a bare file name (no path), within the size bound.
    A member file never holds external data: a policy node reads nothing but the member."""
    model = _parse(data, where)
    external = [t for t in _tensors(model) if t.data_location == TensorProto.EXTERNAL]
    if not external:
        return data
    blobs: dict[str, bytes] = {}
    for tensor in external:
        info = {e.key: e.value for e in tensor.external_data}
        location = info.get("location", "")
        source = directory / location
        if not location or Path(location).name != location or location in (".", ".."):
            raise OnnxMemberError(
                f"{where}: initializer {tensor.name!r} keeps its data in {location!r}: only a file beside it, named "
                "without a path, is read"
            )
        if location not in blobs:
            if source.resolve().parent != directory.resolve():
                raise OnnxMemberError(f"{where}: external data {location!r} links outside {directory}")
            blobs[location] = read_member_file(source, "external data", MAX_ONNX_BYTES, OnnxMemberError)
        blob = blobs[location]
        try:
            offset = int(info.get("offset", "0"))
            length = int(info.get("length", str(len(blob) - offset)))
        except ValueError:
            raise OnnxMemberError(
                f"{where}: initializer {tensor.name!r}: external data offset or length is not a number"
            ) from None
        if offset < 0 or length < 0 or offset + length > len(blob):
            raise OnnxMemberError(
                f"{where}: initializer {tensor.name!r}: bytes {offset}..{offset + length} lie outside {source} "
                f"({len(blob)} bytes)"
            )
        tensor.raw_data = blob[offset : offset + length]
        del tensor.external_data[:]
        tensor.data_location = TensorProto.DEFAULT
    out = model.SerializeToString(deterministic=True)
    if len(out) > MAX_ONNX_BYTES:
        raise OnnxMemberError(f"{where}: {len(out)} bytes with its external data, over {MAX_ONNX_BYTES}")
    return out


def _tensors(model: onnx.ModelProto) -> list[TensorProto]:
    """The graph's initializers and the tensors its nodes' attributes hold."""
    tensors = list(model.graph.initializer)
    for node in model.graph.node:
        tensors += [a.t for a in node.attribute if a.type == onnx.AttributeProto.TENSOR]
    return tensors


ACTION_NAME = re.compile(r"action", re.IGNORECASE)  # an output named like the actions: actions, action, mu_action


def _action_output(outs: list[str], output_name: str | None, where: str) -> str:
    """Which output holds the actions: ``output_name``, else the only one, else the one named like actions."""
    if output_name is not None:
        if output_name not in outs:
            raise OnnxMemberError(
                f"{where}: expected the graph's output to be named {output_name!r}; its outputs are {outs}"
            )
        return output_name
    if len(outs) == 1:
        return outs[0]
    named = [o for o in outs if ACTION_NAME.search(o)]
    if len(named) != 1:
        raise OnnxMemberError(
            f"{where}: the graph has outputs {outs}: name the one holding the actions with output_name"
        )
    return named[0]


def _keep_only_outputs(graph: onnx.GraphProto, outputs: set[str]) -> None:
    """Drop the graph's other outputs, and the nodes and initializers only they needed."""
    needed, kept = set(outputs), []
    for node in reversed(graph.node):
        if needed & set(node.output):
            kept.append(node)
            needed |= set(node.input)
    graph.ClearField("node")
    graph.node.extend(reversed(kept))
    for field in ("output", "initializer"):
        items = [x for x in getattr(graph, field) if x.name in needed]
        graph.ClearField(field)
        getattr(graph, field).extend(items)


def _prepend_normaliser(model: onnx.ModelProto, contract: OnnxContract, mean: Any, std: Any, where: str) -> None:
    """(input - mean) / std in front of the graph: its nodes read the normalised input under a new name."""
    mean, std = np.asarray(mean, dtype=np.float64), np.asarray(std, dtype=np.float64)
    width = contract.width
    if mean.shape != (width,) or std.shape != (width,):
        raise OnnxMemberError(
            f"{where}: the normaliser's mean and std must each hold {width} numbers (the input's width); "
            f"got shapes {mean.shape} and {std.shape}"
        )
    if not (np.isfinite(mean).all() and np.isfinite(std).all() and (std > 0).all()):
        raise OnnxMemberError(f"{where}: the normaliser's mean and std must be finite, and std > 0")
    graph, name = model.graph, contract.input
    inner = f"{name}.normalised"
    for node in graph.node:
        node.input[:] = [inner if i == name else i for i in node.input]
    dtype = np.dtype(contract.dtype)
    graph.initializer.extend(
        [
            numpy_helper.from_array(mean.astype(dtype), f"{name}.normaliser_mean"),
            numpy_helper.from_array(std.astype(dtype), f"{name}.normaliser_std"),
        ]
    )
    head = [
        helper.make_node("Sub", [name, f"{name}.normaliser_mean"], [f"{name}.centred"], name="normaliser_sub"),
        helper.make_node("Div", [f"{name}.centred", f"{name}.normaliser_std"], [inner], name="normaliser_div"),
    ]
    nodes = head + list(graph.node)
    graph.ClearField("node")
    graph.node.extend(nodes)


def _set_contract(model: onnx.ModelProto, contract: OnnxContract) -> None:
    kept = {p.key: p.value for p in model.metadata_props if p.key not in (METADATA_KEY, CONTROL_PERIOD_KEY)}
    if contract.control_period_s is not None:  # the plain entry other tools read, beside the contract
        kept[CONTROL_PERIOD_KEY] = repr(float(contract.control_period_s))
    doc = {"format": FORMAT, **asdict(contract)}
    helper.set_model_props(model, {**kept, METADATA_KEY: json.dumps(doc, sort_keys=True, allow_nan=False)})


class OnnxPolicy:
    """A member run by onnxruntime on one CPU thread; the same act() interface as Policy. A recurrent member
    (``recurrent``) carries its state from one act() to the next, one observation at a time."""

    def __init__(self, contract: OnnxContract, session: onnxruntime.InferenceSession, sha256: str, batch: bool) -> None:
        self.meta = contract
        self.sha256 = sha256  # of the ONNX file
        self.source_sha256 = contract.source_sha256
        self._session = session
        self._batch = batch  # False: the graph takes one row at a time (a fixed batch dimension of 1)
        self._dtype = np.dtype(contract.dtype)
        self._fetch = [contract.output, *(p.output for p in contract.state)]
        self._state: dict[str, np.ndarray] = {}
        self._before: dict[str, np.ndarray] = {}  # the state before the last step, for rewind()
        self.reset_state()

    @property
    def recurrent(self) -> bool:
        """Whether the member carries a state from step to step."""
        return bool(self.meta.state)

    def reset_state(self) -> None:
        """The recurrent state to zeros, as at an episode's start (nothing for a feed-forward member)."""
        self._state = {p.input: np.zeros(p.shape, dtype=self._dtype) for p in self.meta.state}
        self._before = self._state

    def rewind(self) -> None:
        """The recurrent state back to what it was before the last act(): to answer one observation again."""
        self._state = self._before

    def act(self, obs: np.ndarray, params: np.ndarray) -> np.ndarray:
        """obs (obs_dim,) or (n, obs_dim); params (param_dim,) or (n, param_dim) -> action(s), float64; a recurrent
        member takes one observation and moves its state one step. ValueError for inputs of the wrong shape, and
        for a graph that answers with non-finite actions or state (the state then stays where it was)."""
        meta = self.meta
        obs2, params2, single = batch_inputs(meta, obs, params)
        x = obs2 if meta.takes == OBSERVATION else np.concatenate([obs2, params2], axis=1)
        x = np.ascontiguousarray(x, dtype=self._dtype)
        if meta.state:
            if x.shape[0] != 1:
                raise ValueError(f"a recurrent member acts on one observation at a time, got {x.shape[0]}")
            answer = self._session.run(self._fetch, {meta.input: x, **self._state})
            action, state = answer[0], self._next_state(answer[1:])
        else:
            rows = [x] if self._batch else [x[i : i + 1] for i in range(x.shape[0])]
            action, state = np.concatenate([self._session.run([meta.output], {meta.input: r})[0] for r in rows]), {}
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (x.shape[0], meta.act_dim):
            raise ValueError(
                f"the ONNX member answered actions of shape {action.shape}, expected {(x.shape[0], meta.act_dim)}"
            )
        if not np.isfinite(action).all():
            raise ValueError("the ONNX member answered non-finite actions")
        if meta.state:
            self._before, self._state = self._state, state
        return action[0] if single else action

    def _next_state(self, values: list[Any]) -> dict[str, np.ndarray]:
        state = {}
        for pair, value in zip(self.meta.state, values):
            value = np.asarray(value, dtype=self._dtype)
            if value.shape != pair.shape:
                raise ValueError(
                    f"the ONNX member answered state {pair.output!r} of shape {value.shape}, expected {pair.shape}"
                )
            if not np.isfinite(value).all():
                raise ValueError(f"the ONNX member answered a non-finite state {pair.output!r}")
            state[pair.input] = value
        return state


def load_onnx_member(
    path: str | Path, family: TaskFamily, *, sha256: str | None = None, source_sha256: str | None = None
) -> OnnxPolicy:
    """Read and check an ONNX member against ``family``, and against the manifest's hashes where given:
    ``sha256`` of the ONNX file, ``source_sha256`` of the checkpoint it must have been built from."""
    path = Path(path)
    data = read_member_file(path, "member ONNX", MAX_ONNX_BYTES, OnnxMemberError)
    return load_onnx_bytes(data, str(path), family, sha256=sha256, source_sha256=source_sha256)


def load_listed_onnx(directory: str | Path, member: MemberEntry, family: TaskFamily) -> OnnxPolicy:
    """A committee member's own ONNX file, checked against both sha256s its manifest entry lists."""
    return load_onnx_member(
        onnx_path(directory, member), family, sha256=member.onnx_sha256, source_sha256=member.sha256
    )


def load_onnx_bytes(
    data: bytes, where: str, family: TaskFamily, *, sha256: str | None = None, source_sha256: str | None = None
) -> OnnxPolicy:
    """load_onnx_member on bytes already read from ``where``."""
    digest = sha256_bytes(data)
    if sha256 is not None and digest != sha256:
        raise OnnxMemberError(
            f"{where}: sha256 mismatch: the manifest holds {sha256}, the file has {digest} "
            "(it changed after export, or is corrupt)"
        )
    model = _parse(data, where)
    contract = _contract(model, where)
    _check_ops(model, where)
    batch = _check_io(model.graph, contract, where)
    if source_sha256 is not None and contract.source_sha256 != source_sha256:
        raise OnnxMemberError(
            f"{where}: source sha256 mismatch: the manifest holds {source_sha256} for the member's checkpoint, "
            f"the file was built from one with {contract.source_sha256} (re-run pacman-export --onnx)"
        )
    for name, want in (
        ("family", family.name),
        ("obs_dim", family.obs_dim),
        ("act_dim", family.action_dim),
        ("param_dim", family.param_dim),
    ):
        if getattr(contract, name) != want:
            raise OnnxMemberError(f"{where}: contract {name} is {getattr(contract, name)!r}, expected {want!r}")
    try:
        onnx.checker.check_model(model)
    except onnx.checker.ValidationError as err:
        raise OnnxMemberError(f"{where}: not a valid ONNX model: {str(err).splitlines()[0]}") from None
    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1  # a node must not spread over the cores
    try:
        session = onnxruntime.InferenceSession(data, options, providers=["CPUExecutionProvider"])
        policy = OnnxPolicy(contract, session, digest, batch)
        policy.act(np.zeros(contract.obs_dim), np.zeros(contract.param_dim))  # a graph that cannot answer says so now
    except Exception as err:  # onnxruntime raises its own types on a graph it cannot run
        raise OnnxMemberError(f"{where}: onnxruntime cannot run it: {err}") from None
    policy.reset_state()  # the check's step leaves no state behind
    return policy


def _parse(data: bytes, where: str) -> onnx.ModelProto:
    try:
        return onnx.load_model_from_string(data)
    except (DecodeError, ValueError, RuntimeError) as err:
        raise OnnxMemberError(f"{where}: not an ONNX model (truncated or foreign: {err})") from None


def _contract(model: onnx.ModelProto, where: str) -> OnnxContract:
    """The I/O contract in the model's metadata, validated field by field."""
    props = {p.key: p.value for p in model.metadata_props}
    if METADATA_KEY not in props:
        raise OnnxMemberError(
            f"{where}: not a pacman ONNX member (no {METADATA_KEY!r} in the model metadata; "
            "pacman-import makes one of an exported policy)"
        )
    try:
        doc = json.loads(props[METADATA_KEY])
    except json.JSONDecodeError:
        raise OnnxMemberError(f"{where}: model metadata {METADATA_KEY!r} is not valid JSON") from None
    if isinstance(doc, dict) and doc.get("format") == OLD_FORMAT:
        raise OnnxMemberError(
            f"{where}: format {OLD_FORMAT!r} (two float64 inputs) is no longer loaded: re-run "
            f"pacman-export --onnx on its committee ({FORMAT!r}: one float32 input; --dtype float64 keeps float64)"
        )
    if not isinstance(doc, dict) or doc.get("format") not in (FORMAT, FORMAT_2):
        raise OnnxMemberError(f"{where}: contract 'format' must be {FORMAT!r} (or {FORMAT_2!r})")
    keys = _CONTRACT_KEYS if doc["format"] == FORMAT else _CONTRACT_KEYS_2
    if set(doc) != keys:
        raise OnnxMemberError(f"{where}: contract fields wrong: expected {sorted(keys)}, got {sorted(doc)}")
    for name, minimum in (("obs_dim", 1), ("act_dim", 1), ("param_dim", 0)):
        v = doc[name]
        if not isinstance(v, int) or isinstance(v, bool) or v < minimum:
            raise OnnxMemberError(f"{where}: contract {name} must be an integer >= {minimum}, got {v!r}")
    for name, allowed in (("takes", TAKES), ("dtype", tuple(DTYPES)), ("source", SOURCES)):
        if doc[name] not in allowed:
            raise OnnxMemberError(f"{where}: contract {name} must be one of {', '.join(allowed)}; got {doc[name]!r}")
    for name in ("family", "input", "output"):
        if not isinstance(doc[name], str) or not doc[name]:
            raise OnnxMemberError(f"{where}: contract {name} must be a non-empty string, got {doc[name]!r}")
    digest = doc["source_sha256"]
    if not isinstance(digest, str) or len(digest) != 64 or any(c not in "0123456789abcdef" for c in digest):
        raise OnnxMemberError(f"{where}: contract source_sha256 must be 64 lowercase hex digits")
    fields = {k: v for k, v in doc.items() if k != "format"}
    fields["state"] = _contract_state(doc.get("state", []), where)
    period = doc.get(CONTROL_PERIOD_KEY)
    if period is not None and (
        isinstance(period, bool) or not isinstance(period, (int, float)) or not math.isfinite(period) or period <= 0
    ):
        raise OnnxMemberError(f"{where}: contract {CONTROL_PERIOD_KEY} must be null or a number of seconds > 0")
    return OnnxContract(**fields)


def _contract_state(doc: Any, where: str) -> tuple[StatePair, ...]:
    """The contract's state pairs: each an input, an output and a shape of whole numbers >= 1."""
    bad = OnnxMemberError(f"{where}: contract state must be a list of {{input, output, shape}} with distinct names")
    if not isinstance(doc, list):
        raise bad
    pairs = []
    for item in doc:
        if not isinstance(item, dict) or set(item) != {"input", "output", "shape"}:
            raise bad
        shape = item["shape"]
        names_ok = all(isinstance(item[k], str) and item[k] for k in ("input", "output"))
        dims_ok = isinstance(shape, list) and all(
            isinstance(d, int) and not isinstance(d, bool) and d >= 1 for d in shape
        )
        if not (names_ok and dims_ok) or int(np.prod(shape)) > MAX_STATE_VALUES:
            raise bad
        pairs.append(StatePair(item["input"], item["output"], tuple(shape)))
    names = [p.input for p in pairs] + [p.output for p in pairs]
    if len(set(names)) != len(names):
        raise bad
    return tuple(pairs)


def _check_ops(model: onnx.ModelProto, where: str) -> None:
    """Only the ops an actor needs, no functions or subgraphs, no external data."""
    if model.functions:
        raise OnnxMemberError(f"{where}: model functions are not allowed")
    graph = model.graph
    for node in graph.node:
        op = f"op {node.domain + '.' if node.domain else ''}{node.op_type} (node {node.name!r})"
        if node.domain not in ("", "ai.onnx"):
            raise OnnxMemberError(f"{where}: {op} is outside the standard ONNX domain (a custom op)")
        if node.op_type in REFUSED_OPS:
            raise OnnxMemberError(f"{where}: {op} is refused: {REFUSED_OPS[node.op_type]}")
        if not onnx.defs.has(node.op_type):
            raise OnnxMemberError(f"{where}: {op} is not a standard ONNX operator")
        for a in node.attribute:
            if a.type in (onnx.AttributeProto.GRAPH, onnx.AttributeProto.GRAPHS):
                raise OnnxMemberError(f"{where}: node {node.name!r} holds a subgraph")
    for tensor in _tensors(model):
        if tensor.data_location == TensorProto.EXTERNAL:
            raise OnnxMemberError(
                f"{where}: initializer {tensor.name!r} uses external data (it would read other files)"
            )


def _check_io(graph: onnx.GraphProto, contract: OnnxContract, where: str) -> bool:
    """The graph's inputs and outputs are the contract's: the observation (batch, width) and the actions (batch,
    act_dim) in its dtype, and each recurrent state's input and output in its fixed shape; whether the batch
    dimension takes any n (False: a fixed 1)."""
    element = DTYPES[contract.dtype]
    initialised = {t.name for t in graph.initializer}
    inputs = [v for v in graph.input if v.name not in initialised]
    want = (
        f"{contract.input}: {contract.dtype} (n, {contract.width}) -> {contract.output}: {contract.dtype} "
        f"(n, {contract.act_dim})"
    ) + "".join(f", {p.input} -> {p.output}: {list(p.shape)}" for p in contract.state)

    def signature(v: onnx.ValueInfoProto) -> tuple[str, str, list[int | str]]:
        t = v.type.tensor_type
        kind = TensorProto.DataType.Name(t.elem_type) if t.elem_type else "not a tensor"
        return v.name, kind, _dims(v)

    got = f"{[signature(v) for v in inputs]} -> {[signature(v) for v in graph.output]}"
    mismatch = OnnxMemberError(f"{where}: graph inputs/outputs {got} do not match the contract ({want})")
    want_in = [contract.input, *(p.input for p in contract.state)]
    want_out = [contract.output, *(p.output for p in contract.state)]
    if sorted(v.name for v in inputs) != sorted(want_in) or sorted(v.name for v in graph.output) != sorted(want_out):
        raise mismatch
    batches = []
    for value, width in (
        (_value(inputs, contract.input), contract.width),
        (_value(graph.output, contract.output), contract.act_dim),
    ):
        t = value.type.tensor_type
        dims = list(t.shape.dim)
        ok = t.elem_type == element and len(dims) == 2 and dims[1].dim_value == width
        if not ok or (dims[0].dim_value not in (0, 1)):
            raise mismatch
        batches.append(dims[0].dim_value == 0)
    for pair in contract.state:
        for value, fixed in ((_value(inputs, pair.input), True), (_value(graph.output, pair.output), False)):
            dims = _dims(value)
            static = all(isinstance(d, int) for d in dims) and value.type.tensor_type.HasField("shape")
            # an output's shape may be left to onnxruntime (checked on every step); an input's is the file's
            if value.type.tensor_type.elem_type != element or ((fixed or static) and tuple(dims) != pair.shape):
                raise mismatch
    return batches[0]
