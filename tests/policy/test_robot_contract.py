"""The robot contract in a file's metadata (mjlab's and Isaac Lab's layout): pacman-import reads it, checks it against
the other members and the members file (a disagreement is refused with both values), writes the control period into
committee.yaml and the rest into robot_contract.yaml, and prints the robot bridge's command and observation
sections, which the bridge's own parsers accept once the joint limits are added. mjlab is not a dependency: its
``attach_onnx_metadata`` is reproduced as its exporter_utils.py writes the entries (lists comma-separated, numbers
with 3 decimals)."""

from __future__ import annotations

import warnings
from pathlib import Path

import onnx
import pytest
import torch
import yaml

from pacman_ros.committee.directory import ROBOT_CONTRACT_NAME, checkpoint_path
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.policy.onnx_member import load_listed_onnx
from pacman_ros.policy.robot_contract import load_robot_contract
from pacman_ros.robot.command import parse_mapping
from pacman_ros.robot.terms import parse_observation
from pacman_ros.tasks.registry import get_family
from pacman_ros.tools import import_members

FAMILY = get_family("halfcheetah_vel")  # 6 joints, 17 observations, 1 task parameter; 0.05 s a step
JOINTS = ["bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"]
POSE = [0.1, -0.2, 0.3, -0.1, 0.2, -0.3]
METADATA = {
    "run_path": "team/project/abc123",
    "joint_names": JOINTS,
    "joint_stiffness": [20.0] * 6,
    "joint_damping": [0.5] * 6,
    "default_joint_pos": POSE,
    "command_names": ["twist"],
    "observation_names": ["base_lin_vel", "joint_pos", "joint_vel", "command"],
    "action_scale": 0.25,
    "dt": 0.05,
}


def csv(values: list) -> str:
    """mjlab's list_to_csv_str: numbers with 3 decimals, strings as they are, comma-separated."""
    return ",".join(f"{v:.3f}" if isinstance(v, (int, float)) else str(v) for v in values)


def exported(path: Path, metadata: dict, seed: int = 0) -> Path:
    """An actor through torch.onnx.export, then the metadata entries as mjlab's exporter appends them."""
    torch.manual_seed(seed)
    actor = torch.nn.Sequential(torch.nn.Linear(17, 16), torch.nn.ELU(), torch.nn.Linear(16, 6))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(actor, (torch.zeros(1, 17),), str(path), dynamo=False, input_names=["obs"],
                          output_names=["actions"])  # fmt: skip
    model = onnx.load(str(path))
    for key, value in metadata.items():
        entry = onnx.StringStringEntryProto()
        entry.key, entry.value = key, csv(value) if isinstance(value, list) else str(value)
        model.metadata_props.append(entry)
    onnx.save(model, str(path))
    return path


def spec(tmp_path: Path, members: list[dict], **top: object) -> Path:
    path = tmp_path / "members.yaml"
    path.write_text(yaml.safe_dump({"family": FAMILY.name, "epsilon": 0.5, **top, "members": members}))
    return path


def member(file: Path, task: float) -> dict:
    return {"onnx": file.name, "input": "observation", "trained_for": [[task]]}


def test_the_contract_in_the_file_goes_into_the_committee_and_the_bridge_sections(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a = exported(tmp_path / "a.onnx", METADATA)
    b = exported(tmp_path / "b.onnx", {**METADATA, "dt": 0.0502}, seed=1)  # within the 1 % a rate is checked to
    members = [member(a, 0.5), member(b, 2.0)]
    path = spec(tmp_path, members, control_period_s=0.05, joint_names=JOINTS, default_joint_pos=[0.1, -0.2, 0.3,
                -0.1, 0.2, -0.3])  # fmt: skip
    capsys.readouterr()
    assert import_members.main([str(path), str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    manifest = load_manifest(tmp_path / "out")
    assert manifest.control_period_s == 0.05  # the members file's, which the files' agree with
    contract = load_robot_contract(tmp_path / "out")
    assert contract is not None and contract["joint_names"] == JOINTS and contract["action_scale"] == [0.25]
    assert contract["joint_stiffness"] == [20.0] * 6 and contract["observation_names"] == METADATA["observation_names"]
    assert "control_period_s" not in contract  # committee.yaml holds it
    assert "control period: 0.05 s (20 Hz), recorded in committee.yaml" in printed
    for entry in manifest.members:  # every member's file carries the committee's period
        assert load_listed_onnx(tmp_path / "out", entry, FAMILY).meta.control_period_s == 0.05

    section = yaml.safe_load(printed[printed.index("command:") :])
    command = section["command"]
    assert command["controller"] == "position_controller" and command["mode"] == "position"
    assert command["joints"] == JOINTS and command["scale"] == 0.25
    assert command["default_pose"] == dict(zip(JOINTS, POSE))
    assert "lower: [...] and upper: [...] are required" in printed
    mapping = parse_mapping({**command, "lower": [-1.0] * 6, "upper": [1.0] * 6})  # the bridge's own parser
    mapping.check_size(FAMILY.action_dim, "the committee's")
    observation = section["observation"]
    assert observation["slices"] == METADATA["observation_names"]
    assert observation["joint_pos"]["offset"] == "default_pose" and observation["command"] == {"type": "task"}
    terms = parse_observation(
        observation, action_dim=6, param_dim=FAMILY.param_dim, default_pose=dict(zip(JOINTS, POSE))
    )
    assert terms.size == 3 + 6 + 6 + 1
    assert "these slices give 16 values; the members take 17" in printed  # HalfCheetah is no legged robot


def test_a_period_from_decimation_and_a_layout_the_bridge_does_not_know(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    metadata = {k: v for k, v in METADATA.items() if k != "dt"}
    file = exported(tmp_path / "a.onnx", {**metadata, "decimation": 4, "sim_dt": 0.005, "observation_names":
                                          ["base_lin_vel", "height_scan"]})  # fmt: skip
    capsys.readouterr()
    assert import_members.main([str(spec(tmp_path, [member(file, 1.0)])), str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    assert load_manifest(tmp_path / "out").control_period_s == pytest.approx(0.02)
    assert "the halfcheetah_vel simulator steps every 0.05 s" in printed
    assert "the terms ['height_scan'] are not ones the bridge's layout knows" in printed
    assert "observation:" not in printed.replace("# observation:", "")


def test_a_file_without_a_contract_writes_none(tmp_path: Path) -> None:
    file = exported(tmp_path / "a.onnx", {})
    assert import_members.main([str(spec(tmp_path, [member(file, 1.0)])), str(tmp_path / "out")]) == 0
    assert load_manifest(tmp_path / "out").control_period_s is None  # the family's applies
    assert not (tmp_path / "out" / ROBOT_CONTRACT_NAME).exists()


def refused(tmp_path: Path, path: Path, capsys: pytest.CaptureFixture[str], *words: str) -> None:
    capsys.readouterr()
    assert import_members.main([str(path), str(tmp_path / "out")]) == 2
    line = capsys.readouterr().err.strip()
    assert line.startswith("pacman-import: ") and "\n" not in line, line
    for word in words:
        assert word in line, f"{word!r} not in: {line}"
    assert not (tmp_path / "out").exists()


def test_a_contract_that_disagrees_is_refused_with_both_values(
    tmp_path: Path, committee: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a = exported(tmp_path / "a.onnx", METADATA)
    swapped = exported(tmp_path / "b.onnx", {**METADATA, "joint_names": JOINTS[::-1]}, seed=1)
    slow = exported(tmp_path / "c.onnx", {**METADATA, "dt": 0.02}, seed=2)
    where = str(tmp_path / "members.yaml")
    refused(tmp_path, spec(tmp_path, [member(a, 1.0)], control_period_s=0.04), capsys,
            f"control_period_s disagrees: {where} gives 0.04, {tmp_path / 'a.onnx'}'s metadata gives 0.05")  # fmt: skip
    refused(tmp_path, spec(tmp_path, [member(a, 1.0), member(swapped, 2.0)]), capsys, "joint_names disagrees",
            "[bthigh, bshin, bfoot, fthigh, fshin, ffoot]", "[ffoot, fshin, fthigh, bfoot, bshin, bthigh]")  # fmt: skip
    refused(tmp_path, spec(tmp_path, [member(a, 1.0)], default_joint_pos=[0.0] * 6), capsys,
            "default_joint_pos disagrees", "[0, 0, 0, 0, 0, 0]", "[0.1, -0.2, 0.3, -0.1, 0.2, -0.3]")  # fmt: skip
    ours = {"checkpoint": str(checkpoint_path(committee, load_manifest(committee).members[0])), "trained_for": [0.5]}
    refused(tmp_path, spec(tmp_path, [ours, member(slow, 2.0)]), capsys, "control_period_s disagrees",
            "(trained in the family's simulator) gives 0.05", "c.onnx's metadata gives 0.02")  # fmt: skip


@pytest.mark.parametrize(
    ("metadata", "words"),
    [
        ({"default_joint_pos": [0.1] * 5}, ("default_joint_pos holds 5 values for 6 joints",)),
        ({"joint_names": JOINTS[:4]}, ("joint_names names 4 joints", "6 actions")),
        ({"action_scale": "0.25,0.5"}, ("action_scale holds 2 values",)),
        ({"joint_damping": "0.5,x,0.5,0.5,0.5,0.5"}, ("metadata joint_damping: expected numbers",)),
        ({"dt": "fast"}, ("metadata dt: expected a number > 0", "'fast'")),
    ],
    ids=["pose count", "joint count", "scale count", "not a number", "period"],
)
def test_a_contract_that_does_not_fit_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], metadata: dict, words: tuple[str, ...]
) -> None:
    file = exported(tmp_path / "a.onnx", {**METADATA, **metadata})
    refused(tmp_path, spec(tmp_path, [member(file, 1.0)]), capsys, *words)
