"""The robot contract an exported policy carries in its file: what pacman-import reads from an ONNX file's metadata.

mjlab and Isaac Lab velocity policies write their robot contract into the ONNX metadata_props, one string per key,
lists comma-separated (mjlab's ``attach_onnx_metadata``, numbers with 3 decimals): ``joint_names``,
``joint_stiffness``, ``joint_damping``, ``default_joint_pos``, ``command_names``, ``observation_names`` and
``action_scale`` (one number, or one per joint). A control period is read from ``control_period_s``, ``step_dt``,
``control_dt``, ``policy_dt`` or ``dt`` (seconds per policy step), else from ``decimation`` times ``sim_dt`` or
``physics_dt``. A members file may state the same keys (YAML lists and numbers); whatever both give must agree.

What a committee's members agree on is written beside committee.yaml as ``robot_contract.yaml`` (the control period
goes into committee.yaml itself, ``control_period_s``), and ``bridge_sections`` turns it into the robot bridge's
``command:`` section and, where the observation names are terms the bridge's layout knows, its ``observation:``
slices, for the user to review (docs/robot.md section 3). No torch, no ROS.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from pacman_ros.committee.control_period import RATE_TOLERANCE
from pacman_ros.committee.directory import ROBOT_CONTRACT_NAME

FORMAT = "pacman-robot-contract/1"
CONTROL_PERIOD = "control_period_s"
NAMES = ("joint_names", "command_names", "observation_names")  # comma-separated names
PER_JOINT = ("joint_stiffness", "joint_damping", "default_joint_pos")  # comma-separated numbers, one per joint
ACTION_SCALE = "action_scale"  # one number, or one per joint
KEYS = (CONTROL_PERIOD, *NAMES, *PER_JOINT, ACTION_SCALE)
PERIOD_KEYS = (CONTROL_PERIOD, "step_dt", "control_dt", "policy_dt", "dt")  # seconds per policy step, first found
DECIMATION, SIM_DT_KEYS = "decimation", ("sim_dt", "physics_dt")  # or the sim's step times its decimation
NUMBER_TOLERANCE = 5e-4  # mjlab writes 3 decimals: a value rounded there is within half a unit of the last one

Contract = dict[str, Any]  # key -> float (control_period_s), list[str] (NAMES) or list[float] (the rest)


class RobotContractError(ValueError):
    """A contract that cannot be read, does not fit the family, or disagrees with another; names both sides."""


def from_metadata(props: Mapping[str, str], where: str) -> Contract:
    """The contract in a file's metadata_props (mjlab / Isaac Lab layout); {} where the file holds none."""
    found: Contract = {}
    for key in NAMES:
        if key in props:
            found[key] = [n.strip() for n in props[key].split(",") if n.strip()]
    for key in (*PER_JOINT, ACTION_SCALE):
        if key in props:
            found[key] = _numbers(props[key].split(","), f"{where}: metadata {key}")
    period = next((k for k in PERIOD_KEYS if k in props), None)
    if period is not None:
        found[CONTROL_PERIOD] = _period(props[period], f"{where}: metadata {period}")
    elif DECIMATION in props and (sim := next((k for k in SIM_DT_KEYS if k in props), None)):
        decimation = _period(props[DECIMATION], f"{where}: metadata {DECIMATION}")
        found[CONTROL_PERIOD] = decimation * _period(props[sim], f"{where}: metadata {sim}")
    return found


def from_spec(doc: Mapping[str, Any], where: str) -> Contract:
    """The contract a members file states at its top level (KEYS): lists or comma-separated strings, numbers."""
    given: Contract = {}
    for key in KEYS:
        if key not in doc:
            continue
        value = doc[key]
        if key == CONTROL_PERIOD:
            given[key] = _period(value, f"{where}: field {key!r}")
            continue
        items = value.split(",") if isinstance(value, str) else value if isinstance(value, list) else [value]
        if key in NAMES:
            if not all(isinstance(n, str) and n.strip() for n in items):
                raise RobotContractError(f"{where}: field {key!r}: expected a list of names; got {value!r}")
            given[key] = [n.strip() for n in items]
        else:
            given[key] = _numbers(items, f"{where}: field {key!r}")
    return given


def check_fits(contract: Contract, act_dim: int, where: str) -> None:
    """The per-joint lists hold one value per action (joint_names' count where given), action_scale one or as many."""
    joints = len(contract.get("joint_names", [])) or act_dim
    if joints != act_dim:
        raise RobotContractError(
            f"{where}: joint_names names {joints} joints, but the family's policies give {act_dim} actions"
        )
    for key in PER_JOINT:
        if key in contract and len(contract[key]) != joints:
            raise RobotContractError(f"{where}: {key} holds {len(contract[key])} values for {joints} joints")
    scales = len(contract.get(ACTION_SCALE, [1.0]))
    if scales not in (1, joints):
        raise RobotContractError(
            f"{where}: {ACTION_SCALE} holds {scales} values: expected 1, or one per joint ({joints})"
        )


def merge(contracts: list[tuple[str, Contract]]) -> Contract:
    """The contracts (each with where it came from) as one: a key the first of them gives, the others must give
    alike; RobotContractError quoting both values and where each came from."""
    merged: Contract = {}
    origin: dict[str, str] = {}
    for where, contract in contracts:
        for key, value in contract.items():
            if key not in merged:
                merged[key], origin[key] = value, where
            elif not _same(key, merged[key], value):
                raise RobotContractError(
                    f"{key} disagrees: {origin[key]} gives {_show(merged[key])}, {where} gives {_show(value)}"
                )
    return merged


def robot_keys(contract: Contract) -> Contract:
    """The keys that go into robot_contract.yaml: all but the control period (committee.yaml holds it)."""
    return {k: v for k, v in contract.items() if k != CONTROL_PERIOD}


def dump_robot_contract(contract: Contract) -> bytes:
    """robot_contract.yaml's bytes: the format and the keys found, in KEYS order."""
    doc = {"format": FORMAT, **{k: contract[k] for k in KEYS if k in contract and k != CONTROL_PERIOD}}
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=120).encode()


def load_robot_contract(directory: str | Path) -> Contract | None:
    """A committee's robot_contract.yaml (None where it has none); RobotContractError for one that is not ours."""
    path = Path(directory) / ROBOT_CONTRACT_NAME
    if not path.is_file():
        return None
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise RobotContractError(f"{path}: not readable YAML: {str(err).splitlines()[0]}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise RobotContractError(f"{path}: expected format {FORMAT!r}")
    unknown = sorted(k for k in doc if k not in KEYS or k == CONTROL_PERIOD)  # committee.yaml holds the period
    unknown.remove("format")
    if unknown:
        raise RobotContractError(f"{path}: unknown fields {unknown}")
    return from_spec({k: v for k, v in doc.items() if k != "format"}, str(path))


# The observation terms of mjlab's and Isaac Lab's velocity tasks that the bridge's layout reads (docs/robot.md
# section 3): name -> the slice, given the policy's joints.
_XYZ = ("x", "y", "z")
_TERMS: dict[str, Any] = {
    "base_lin_vel": lambda j: {
        "type": "odometry",
        "topic": "odom",
        "fields": [f"twist.twist.linear.{a}" for a in _XYZ],
    },
    "base_ang_vel": lambda j: {"type": "imu", "topic": "imu/data", "fields": [f"angular_velocity.{a}" for a in _XYZ]},
    "projected_gravity": lambda j: {"type": "imu", "topic": "imu/data", "term": "projected_gravity"},
    "joint_pos": lambda j: {
        "type": "joint_state",
        "topic": "joint_states",
        "field": "position",
        "joints": list(j),
        "offset": "default_pose",
    },
    "joint_vel": lambda j: {"type": "joint_state", "topic": "joint_states", "field": "velocity", "joints": list(j)},
    "actions": lambda j: {"type": "last_action"},
    "command": lambda j: {"type": "task"},
}
_TERMS.update(
    joint_pos_rel=_TERMS["joint_pos"],
    joint_vel_rel=_TERMS["joint_vel"],
    last_action=_TERMS["actions"],
    velocity_commands=_TERMS["command"],
    generated_commands=_TERMS["command"],
)
_WIDTHS = {"odometry": 3, "imu": 3}


def bridge_sections(contract: Contract, *, width: int, act_dim: int, param_dim: int) -> str:
    """The robot bridge's ``command:`` section from the contract (and its ``observation:`` slices where every
    observation name is a term the layout knows), as YAML with comments, for the user to review; "" where the
    contract names no joints. ``width``: the members' input width, which the slices are compared with."""
    joints = contract.get("joint_names")
    if not joints:
        return ""
    command: dict[str, Any] = {
        "type": "forward_command",
        "controller": "position_controller",
        "mode": "position",
        "joints": list(joints),
    }
    if "default_joint_pos" in contract:
        command["default_pose"] = dict(zip(joints, contract["default_joint_pos"]))
    if ACTION_SCALE in contract:
        scale = contract[ACTION_SCALE]
        command["scale"] = scale[0] if len(set(scale)) == 1 else scale
    lines = [
        "# The robot bridge's sections from the members' file metadata, for review (docs/robot.md section 3).",
        "# joints: the policy's order (joint_names); where the controller orders them otherwise, give its order",
        "# as joints and this one as policy_joints.",
        _yaml({"command": command}).rstrip(),
        "  # lower: [...] and upper: [...] are required: the joints' limits, in the order of joints",
    ]
    if "default_joint_pos" not in contract:
        lines.append("  # default_pose: not in the file (mode position needs it)")
    names = contract.get("observation_names", [])
    unknown = [n for n in names if n not in _TERMS]
    if names and not unknown:
        slices = {n: _TERMS[n](joints) for n in names}
        if "default_joint_pos" not in contract:
            for s in slices.values():
                s.pop("offset", None)
        lines.append(_yaml({"observation": {"slices": names, **slices}}).rstrip())
        sizes = {"joint_state": len(joints), "last_action": act_dim, "task": param_dim}
        total = sum(_WIDTHS.get(s["type"], sizes.get(s["type"], 0)) for s in slices.values())
        if total != width:
            lines.append(f"# these slices give {total} values; the members take {width}: check the terms' history")
    elif names:
        lines.append(f"# observation: the terms {unknown} are not ones the bridge's layout knows: write its slices")
    return "\n".join(lines) + "\n"


def _yaml(doc: Any) -> str:
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=120)


def _numbers(items: list[Any], where: str) -> list[float]:
    try:
        values = [float(x) for x in items if not (isinstance(x, str) and not x.strip())]
    except (TypeError, ValueError):
        raise RobotContractError(f"{where}: expected numbers; got {items!r}") from None
    if not values or not all(math.isfinite(v) for v in values) or any(isinstance(x, bool) for x in items):
        raise RobotContractError(f"{where}: expected finite numbers; got {items!r}")
    return values


def _period(value: Any, where: str) -> float:
    try:
        seconds = float(value)
    except (TypeError, ValueError):
        raise RobotContractError(f"{where}: expected a number > 0; got {value!r}") from None
    if isinstance(value, bool) or not math.isfinite(seconds) or seconds <= 0:
        raise RobotContractError(f"{where}: expected a number > 0; got {value!r}")
    return seconds


def _same(key: str, a: Any, b: Any) -> bool:
    if key == CONTROL_PERIOD:
        return abs(a - b) <= RATE_TOLERANCE * max(a, b)
    if key in NAMES:
        return bool(a == b)
    if key == ACTION_SCALE and 1 in (len(a), len(b)):  # one number stands for one per joint
        a, b = (a * len(b), b) if len(a) == 1 else (a, b * len(a))
    return len(a) == len(b) and all(abs(x - y) <= NUMBER_TOLERANCE for x, y in zip(a, b))


def _show(value: Any) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value) + "]"
    return f"{value:g}"
