"""pacman-import MEMBERS.yaml OUT: a committee directory from policies that already exist.

MEMBERS.yaml names the family and one entry per member: an ONNX file exported by another tool (Isaac Lab,
Stable-Baselines3, RSL-RL, ``torch.onnx.export``: one float input, one output of actions, and for a recurrent
policy its state inputs and outputs), a TorchScript file (Isaac Lab's policy.pt, converted with torch), or a member
checkpoint of this project, and the task parameters the policy was trained for (docs/import.md):

    family: halfcheetah_vel
    norm: linf                    # optional (default linf): the distance of the cover
    epsilon: 0.5                  # optional: default the smallest radius covering every member's own tasks
    control_period_s: 0.05        # optional, like joint_names, default_joint_pos, action_scale, ...: checked
                                  # against what the files' metadata say (policy/robot_contract.py)
    members:
      - onnx: slow.onnx           # paths are relative to this file
        input: observation        # what the graph takes: observation, or observation+task_parameters
        trained_for: [0.5]        # one parameter vector, or a list of vectors and task ids
        normaliser: slow.npz      # optional: arrays 'mean' and 'std' over the input, put in front of the graph
        input_name: obs           # optional: the names the graph's input and output must have
        output_name: actions
        state: {h_in: h_out}      # optional: recurrent state pairs beyond those paired by name (h_in -> h_out)
        name: slow                # optional (default member_<k>)
      - torchscript: policy.pt    # torch.jit.load only; needs the train extra
        input: observation
        trained_for: [1.5]
      - checkpoint: member_1.safetensors
        trained_for: [vel_2.500]

Each member's representative is the centre of the box around its tasks; the cover, its memberships and
coverage follow from the representatives and epsilon (committee/cover.py). Every member gets an ONNX file
(a checkpoint's is built and checked as pacman-export --onnx does; a foreign one is checked, given its
normaliser and the contract in its metadata, policy/onnx_member.py), a checkpoint keeps its file too, and the
manifest lists every file with its sha256. Policy nodes serve the result with ``backend: onnx``. The robot contract
the files' metadata carry (mjlab / Isaac Lab: joint names, default pose, action scale, observation and command names,
control period) must agree across the members and with the members file: the control period goes into
committee.yaml, the rest into robot_contract.yaml, and the robot bridge's command section is printed for review.

Everything is read and checked before the first file is written; a refusal is one line naming the file and
the reason (exit code 2), and OUT is left as it was. OUT must not exist or be empty.
"""

from __future__ import annotations

import argparse
import io
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import onnx
import yaml

from pacman_ros.committee.control_period import rate_problem
from pacman_ros.committee.cover import NORMS, Norm, evaluate_cover, pairwise_distance
from pacman_ros.committee.directory import (
    MEMBERS_DIR,
    ROBOT_CONTRACT_NAME,
    atomic_write,
    member_checkpoint_name,
    member_onnx_name,
    sha256_bytes,
)
from pacman_ros.committee.manifest import (
    Manifest,
    ManifestError,
    TaskEntry,
    load_manifest,
    manifest_from_cover,
    write_manifest,
)
from pacman_ros.policy import robot_contract
from pacman_ros.policy.checkpoint import MAX_CHECKPOINT_BYTES, CheckpointError, read_checkpoint, read_member_file
from pacman_ros.policy.onnx_member import (
    CONDITIONED,
    MAX_ONNX_BYTES,
    TAKES,
    OnnxMemberError,
    adopt_onnx,
    inline_external_data,
    load_listed_onnx,
    with_control_period,
)
from pacman_ros.policy.robot_contract import CONTROL_PERIOD, RobotContractError
from pacman_ros.tasks.family import DescriptorError, Task, TaskFamily
from pacman_ros.tasks.registry import get_family
from pacman_ros.tools.export import checked_onnx

_TOP_KEYS = {"family", "norm", "epsilon", "members", *robot_contract.KEYS}
_FILE_KEYS = ("onnx", "torchscript", "checkpoint")  # exactly one per member
_FOREIGN_KEYS = {"normaliser", "input_name", "output_name", "state"}  # of an ONNX or TorchScript member
_MEMBER_KEYS = {*_FILE_KEYS, *_FOREIGN_KEYS, "input", "trained_for", "name"}


class SpecError(ValueError):
    """A members file that does not say what to import; the message names the file and the field."""


@dataclass
class Imported:
    """One member, read and checked: its files' bytes and the tasks it was trained for."""

    name: str
    tasks: list[Task]
    onnx: bytes
    checkpoint: bytes | None = None
    files: list[str] = field(default_factory=list)  # where its bytes came from, for the report
    contract: robot_contract.Contract = field(default_factory=dict)  # what its file's metadata say
    told_by: str = ""  # where the contract came from, for a refusal


def import_committee(spec_path: str | Path, out: str | Path) -> Path:
    """Read ``spec_path``, check every member, then write the committee directory ``out``; the manifest's path."""
    spec_path, out = Path(spec_path), Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise SpecError(f"{out}: exists and is not an empty directory (pacman-import writes a new committee)")
    spec = _read_spec(spec_path)
    where = str(spec_path)
    try:
        family = get_family(_string(spec, "family", where))
    except ValueError as err:  # an unknown family, or a plugin that cannot be used
        raise SpecError(f"{where}: field 'family': {err}") from None
    norm = spec.get("norm", "linf")
    if norm not in NORMS:
        raise SpecError(f"{where}: field 'norm': expected one of {', '.join(NORMS)}; got {norm!r}")
    members_doc = spec.get("members")
    if not isinstance(members_doc, list) or not members_doc:
        raise SpecError(f"{where}: field 'members': expected a non-empty list of members")
    members = [_member(doc, i, spec_path, family) for i, doc in enumerate(members_doc)]
    names = [m.name for m in members]
    if len(set(names)) != len(names):
        raise SpecError(f"{where}: field 'members[].name': expected unique names; got {names}")
    manifest = _manifest(members, family, norm, spec.get("epsilon"), where)
    contract = _robot_contract(spec, members, family, where)
    period = contract.get(CONTROL_PERIOD)
    manifest.control_period_s = period
    if period is not None:
        for member in members:
            member.onnx = with_control_period(member.onnx, period)
    (out / MEMBERS_DIR).mkdir(parents=True, exist_ok=True)
    if robot_contract.robot_keys(contract):
        atomic_write(out / ROBOT_CONTRACT_NAME, robot_contract.dump_robot_contract(contract))
    for entry, member in zip(manifest.members, members):
        entry.name = member.name
        entry.onnx = member_onnx_name(entry.index)
        atomic_write(out / entry.onnx, member.onnx)
        entry.onnx_sha256 = sha256_bytes(member.onnx)
        if member.checkpoint is not None:
            entry.checkpoint = member_checkpoint_name(entry.index)
            atomic_write(out / entry.checkpoint, member.checkpoint)
            entry.sha256 = sha256_bytes(member.checkpoint)
    return write_manifest(out, manifest)


def _read_spec(path: Path) -> dict[str, Any]:
    try:
        doc = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise SpecError(f"{path}: no such members file") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise SpecError(f"{path}: not readable YAML: {str(err).splitlines()[0]}") from None
    if not isinstance(doc, dict):
        raise SpecError(f"{path}: expected a mapping with {sorted(_TOP_KEYS)}")
    unknown = sorted(set(doc) - _TOP_KEYS)
    if unknown:
        raise SpecError(f"{path}: unknown fields {unknown}: expected {sorted(_TOP_KEYS)}")
    return doc


def _string(doc: dict[str, Any], key: str, where: str) -> str:
    value = doc.get(key)
    if not isinstance(value, str) or not value:
        raise SpecError(f"{where}: field {key!r}: expected a non-empty string; got {value!r}")
    return value


def _member(doc: Any, index: int, spec_path: Path, family: TaskFamily) -> Imported:
    """One member entry, its files read and checked."""
    where = f"{spec_path}: members[{index}]"
    if not isinstance(doc, dict):
        raise SpecError(f"{where}: expected a mapping with 'onnx', 'torchscript' or 'checkpoint' and 'trained_for'")
    unknown = sorted(set(doc) - _MEMBER_KEYS)
    if unknown:
        raise SpecError(f"{where}: unknown fields {unknown}: expected some of {sorted(_MEMBER_KEYS)}")
    kinds = [k for k in _FILE_KEYS if k in doc]
    if len(kinds) != 1:
        raise SpecError(
            f"{where}: expected exactly one of 'onnx' (a file another tool exported), 'torchscript' (a policy.pt) "
            "or 'checkpoint'"
        )
    name = doc.get("name", f"member_{index}")
    if not isinstance(name, str) or not name:
        raise SpecError(f"{where}: field 'name': expected a non-empty string; got {name!r}")
    tasks = _trained_for(doc.get("trained_for"), where, family)
    kind = kinds[0]
    file = spec_path.parent / _string(doc, kind, where)
    takes = doc.get("input", CONDITIONED if kind == "checkpoint" else None)
    if takes not in TAKES:
        raise SpecError(f"{where}: field 'input': expected {' or '.join(TAKES)} (what {file} takes); got {takes!r}")
    if kind == "checkpoint":
        extra = sorted(_FOREIGN_KEYS & set(doc))
        if takes != CONDITIONED or extra:
            raise SpecError(
                f"{where}: a checkpoint takes {CONDITIONED} and holds its normaliser; "
                f"got input {takes!r}{f' and {extra}' if extra else ''}"
            )
        data = read_member_file(file, "checkpoint", MAX_CHECKPOINT_BYTES)
        meta, tensors, sha = read_checkpoint(
            file, family=family.name, obs_dim=family.obs_dim, act_dim=family.action_dim, param_dim=family.param_dim
        )
        if sha != sha256_bytes(data):
            raise CheckpointError(f"{file}: changed while it was read")
        onnx = checked_onnx(meta, tensors, sha, family, tasks[0], "float32", str(file))
        # trained in the family's simulator, at its control period
        period = {} if family.control_period_s is None else {CONTROL_PERIOD: family.control_period_s}
        return Imported(name, tasks, onnx, data, [str(file)], period, f"{file} (trained in the family's simulator)")
    normaliser = None
    files = [str(file)]
    if "normaliser" in doc:
        normaliser_file = spec_path.parent / _string(doc, "normaliser", where)
        normaliser = _normaliser(normaliser_file)
        files.append(str(normaliser_file))
    names = {}
    for key in ("input_name", "output_name"):
        if key in doc:
            names[key] = _string(doc, key, where)
    state = _state(doc.get("state", {}), where)
    what = "TorchScript policy" if kind == "torchscript" else "member ONNX"
    data = read_member_file(file, what, MAX_ONNX_BYTES, OnnxMemberError)
    source = sha256_bytes(data)
    if kind == "torchscript":
        from pacman_ros.tools.torchscript import torchscript_to_onnx  # torch: only for a TorchScript file

        data = torchscript_to_onnx(data, str(file), family.obs_dim + (family.param_dim if takes == CONDITIONED else 0))
    else:
        data = inline_external_data(data, str(file), file.parent)  # the dynamo exporter's policy.onnx.data
    contract = robot_contract.from_metadata(_metadata(data), str(file))
    onnx = adopt_onnx(
        data,
        str(file),
        family,
        takes,
        normaliser=normaliser,
        state=state,
        control_period_s=contract.get(CONTROL_PERIOD),
        source_sha256=source,
        **names,
    )
    return Imported(name, tasks, onnx, None, files, contract, f"{file}'s metadata")


def _state(value: Any, where: str) -> dict[str, str]:
    """The members file's ``state``: recurrent state input -> the output giving its next value."""
    if not isinstance(value, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in value.items()):
        raise SpecError(f"{where}: field 'state': expected a mapping of state inputs to outputs; got {value!r}")
    return value


def _metadata(data: bytes) -> dict[str, str]:
    """An ONNX file's metadata_props (the bytes parsed once already: they are a model)."""
    return {p.key: p.value for p in onnx.load_model_from_string(data).metadata_props}


def _robot_contract(
    spec: dict[str, Any], members: list[Imported], family: TaskFamily, where: str
) -> robot_contract.Contract:
    """What the members file and every member's file say of the robot, as one; each key agreeing wherever given."""
    given = robot_contract.from_spec(spec, where)
    sources = [(where, given)] + [(m.told_by, m.contract) for m in members]
    contract = robot_contract.merge(sources)
    robot_contract.check_fits(contract, family.action_dim, where)
    return contract


def _trained_for(value: Any, where: str, family: TaskFamily) -> list[Task]:
    """The tasks of 'trained_for': one vector of param_dim numbers, or a list of vectors and task ids."""
    where = f"{where}: field 'trained_for'"
    expected = f"{family.param_dim} number(s), or a list of such vectors and task ids of {family.name!r}"
    if not isinstance(value, list) or not value:
        raise SpecError(f"{where}: expected {expected}; got {value!r}")
    numbers = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    items = [value] if numbers else value
    tasks = []
    try:
        for item in items:
            if isinstance(item, str):
                tasks.append(family.resolve(task_id=item))
            elif isinstance(item, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in item):
                tasks.append(family.task_from_params(family.check_params(item)))
            else:
                raise SpecError(f"{where}: expected {expected}; got {item!r}")
    except DescriptorError as err:
        hint = " (a set of vectors is a list of lists: [[0.5], [0.8]])" if numbers and len(value) > 1 else ""
        raise SpecError(f"{where}: {err}{hint}") from None
    return tasks


def _normaliser(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Arrays 'mean' and 'std' from an .npz file (never pickled objects)."""
    data = read_member_file(path, "normaliser", MAX_ONNX_BYTES, OnnxMemberError)
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            return np.asarray(npz["mean"], dtype=np.float64).reshape(-1), np.asarray(
                npz["std"], dtype=np.float64
            ).reshape(-1)
    except (OSError, ValueError, KeyError) as err:
        raise OnnxMemberError(f"{path}: expected an .npz file with arrays 'mean' and 'std': {err}") from None


def _manifest(members: list[Imported], family: TaskFamily, norm: Norm, epsilon: Any, where: str) -> Manifest:
    """The manifest of the members' cover: representatives at the centres of their tasks' boxes."""
    by_id: dict[str, Task] = {}
    for member in members:
        for task in member.tasks:
            known = by_id.setdefault(task.task_id, task)
            if not np.array_equal(known.params, task.params):
                raise SpecError(f"{where}: task {task.task_id!r} is given with two different parameter vectors")
    tasks = [TaskEntry(t.task_id, t.params, "train") for t in by_id.values()]
    reps = np.stack([(np.min(p, 0) + np.max(p, 0)) / 2 for p in ([t.params for t in m.tasks] for m in members)])
    needed = max(
        float(pairwise_distance(np.stack([t.params for t in m.tasks]), reps[k : k + 1], norm).max())
        for k, m in enumerate(members)
    )
    if epsilon is None:
        if needed <= 0:
            raise SpecError(
                f"{where}: field 'epsilon': every member was trained for a single task, so no radius follows from "
                "them: give epsilon, the distance from its task within which you trust each member"
            )
        epsilon = needed
    if isinstance(epsilon, bool) or not isinstance(epsilon, (int, float)) or not np.isfinite(epsilon) or epsilon <= 0:
        raise SpecError(f"{where}: field 'epsilon': expected a finite number > 0; got {epsilon!r}")
    params = np.stack([t.params for t in tasks])
    cover = evaluate_cover(params, reps, float(epsilon), norm)
    return manifest_from_cover(cover, family.name, tasks, method="manual", seed=0)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="pacman-import", description=__doc__.split("\n\n")[0])
    p.add_argument("members", help="YAML file naming the family and each member's file and tasks")
    p.add_argument("out", help="the committee directory to write (must not exist, or be empty)")
    args = p.parse_args(argv)
    try:
        path = import_committee(args.members, args.out)
    except (SpecError, CheckpointError, ManifestError, RobotContractError, OSError) as err:
        print(f"pacman-import: {err}", file=sys.stderr)
        return 2
    manifest = load_manifest(path.parent)
    family = get_family(manifest.family)
    print(
        f"{path}: {manifest.k} members of {manifest.family}, epsilon {manifest.epsilon:g} ({manifest.norm}), "
        f"coverage {manifest.coverage:.0%} of the {len(manifest.tasks)} tasks they were trained for; "
        "serve it with backend: onnx (docs/import.md)"
    )
    for entry in manifest.members:
        state = load_listed_onnx(path.parent, entry, family).meta.state
        if state:
            pairs = ", ".join(f"{p.input} -> {p.output} {list(p.shape)}" for p in state)
            print(f"{entry.name}: recurrent, state {pairs}: zeros at each episode's start, switch and swap")
    _report_period(manifest.control_period_s, family)
    contract = robot_contract.load_robot_contract(path.parent)
    if contract:
        print(f"{path.parent / ROBOT_CONTRACT_NAME}: {', '.join(contract)}")
        sections = robot_contract.bridge_sections(
            contract, width=family.obs_dim, act_dim=family.action_dim, param_dim=family.param_dim
        )
        print(sections, end="")
    return 0


def _report_period(period: float | None, family: TaskFamily) -> None:
    """Say which control period the committee records, and where it differs from the family's simulator."""
    if period is None:
        known = f" ({family.control_period_s:g} s)" if family.control_period_s is not None else ""
        print(f"control period: not in the files; the family's{known} applies")
        return
    print(f"control period: {period:g} s ({1 / period:g} Hz), recorded in committee.yaml")
    if family.control_period_s is not None and rate_problem(1 / family.control_period_s, period):
        print(
            f"  the {family.name} simulator steps every {family.control_period_s:g} s: the sim node refuses this "
            "committee at its own rate (a robot bridge runs it at the recorded period)"
        )


if __name__ == "__main__":
    sys.exit(main())
