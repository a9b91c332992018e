"""pacman-launch plans the robot bridge in the sim's place: one of the two, on the selector's committee."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from harness.graph import REPO
from pacman_ros.tools.launch import LaunchError, plan

SHIPPED = REPO / "params" / "halfcheetah_vel_robot.yaml"


def robot_file(tmp_path: Path, edit: dict | None = None) -> Path:
    doc = yaml.safe_load(SHIPPED.read_text())
    doc["/**"]["ros__parameters"]["committee"] = str(REPO / "committees" / "halfcheetah_vel")
    doc.update(edit or {})
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def test_the_shipped_robot_file_plans_a_managed_bridge_in_the_sims_place(tmp_path: Path) -> None:
    specs = {s.name: s for s in plan(robot_file(tmp_path))}
    assert set(specs) == {"pacman_robot_bridge", "pacman_selector", *(f"pacman_policy_{k}" for k in range(3))}
    assert specs["pacman_robot_bridge"].module == "sim_bridge.robot_bridge" and specs["pacman_robot_bridge"].managed


@pytest.mark.parametrize(
    ("edit", "refusal"),
    [
        ({"pacman_sim": {"ros__parameters": {"family": "halfcheetah_vel"}}}, "not both or none"),
        ({"pacman_robot_bridge": {"ros__parameters": {"committee": "elsewhere"}}}, "pacman_robot_bridge parameter"),
    ],
    ids=["sim-and-bridge", "another-committee"],
)
def test_a_robot_file_that_is_not_one_graph_is_refused(tmp_path: Path, edit: dict, refusal: str) -> None:
    with pytest.raises(LaunchError, match=refusal):
        plan(robot_file(tmp_path, edit))


def test_a_file_with_neither_sim_nor_bridge_is_refused(tmp_path: Path) -> None:
    path = robot_file(tmp_path)
    doc = yaml.safe_load(path.read_text())
    doc.pop("pacman_robot_bridge")
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(LaunchError, match="expected one pacman_sim section or one pacman_robot_bridge section"):
        plan(path)
