"""pacman-launch reads a ROS 2 parameter file into one process per node and refuses inconsistent graphs."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from harness.graph import write_params
from pacman_ros.tools.launch import main
from pacman_ros.tools.launch_plan import LaunchError, composed, plan


def test_plan_has_one_process_per_node_with_the_params_file(committee: Path, tmp_path: Path) -> None:
    params = write_params(tmp_path / "graph.yaml", committee)
    specs = plan(params)
    assert [s.name for s in specs] == [
        "pacman_sim",
        "pacman_selector",
        "pacman_policy_0",
        "pacman_policy_1",
        "pacman_policy_2",
    ]
    command = specs[2].command(params)
    assert command[1:3] == ["-m", "pacman_ros.nodes.policy"]
    assert command[3:] == ["--ros-args", "-r", "__node:=pacman_policy_0", "--params-file", str(params)]


def test_a_selector_with_a_task_source_runs_as_the_task_stream(committee: Path, tmp_path: Path) -> None:
    params = write_params(tmp_path / "graph.yaml", committee)
    doc = yaml.safe_load(params.read_text())
    doc["pacman_selector"]["ros__parameters"]["task_source"] = {"type": "twist", "params": ["linear.x"]}
    params.write_text(yaml.safe_dump(doc))
    selector = next(s for s in plan(params) if s.name == "pacman_selector")
    assert selector.command(params)[1:3] == ["-m", "pacman_ros.nodes.task_stream"]


def test_a_policy_section_without_member_gets_it_from_its_name(committee: Path, tmp_path: Path) -> None:
    params = write_params(tmp_path / "graph.yaml", committee)
    doc = yaml.safe_load(params.read_text())
    doc["pacman_policy_2"]["ros__parameters"].pop("member")
    params.write_text(yaml.safe_dump(doc))
    spec = next(s for s in plan(params) if s.name == "pacman_policy_2")
    assert spec.extra_args == ["-p", "member:=2"]


@pytest.mark.parametrize(
    "edit, expected",
    [
        (lambda d: d.update(pacman_planner={"ros__parameters": {}}), "unknown node 'pacman_planner'"),
        (lambda d: d["pacman_policy_1"]["ros__parameters"].update(member=2), "sets member 2: expected 1"),
        (lambda d: d.pop("pacman_policy_2"), "missing [2]"),
        (
            lambda d: d["pacman_sim"]["ros__parameters"].update(family="humanoid_dir"),
            "committee serves 'halfcheetah_vel'",
        ),
        (lambda d: d.pop("pacman_selector"), "no pacman_selector section"),
        (lambda d: d["pacman_sim"].update(extra=1), "exactly one key 'ros__parameters'"),
        (lambda d: d["/**"]["ros__parameters"].update(committee="/nonexistent"), "no such file"),
    ],
)
def test_inconsistent_graphs_are_refused_with_the_reason(committee: Path, tmp_path: Path, edit, expected: str) -> None:
    params = write_params(tmp_path / "graph.yaml", committee)
    doc = yaml.safe_load(params.read_text())
    edit(doc)
    params.write_text(yaml.safe_dump(doc))
    with pytest.raises(LaunchError, match=expected.replace("[", r"\[").replace("]", r"\]")):
        plan(params)


def test_bad_files_exit_2_with_a_message(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "bad.yaml").write_text("pacman_sim: [1, 2]\n")
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path / "bad.yaml")])
    assert exit_info.value.code == 2
    assert "expected exactly one key 'ros__parameters'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path / "missing.yaml")])
    assert exit_info.value.code == 2


def test_dry_run_prints_the_commands(committee: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    params = write_params(tmp_path / "graph.yaml", committee)
    assert main([str(params), "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 5 and all("--params-file" in line for line in lines)


def test_the_launcher_starts_each_node_through_the_parent_watch(committee: Path, tmp_path: Path) -> None:
    params = write_params(tmp_path / "graph.yaml", committee)
    command = plan(params)[2].command(params, watched=True)
    assert command[1:4] == ["-m", "pacman_ros.nodes.parent_watch", "pacman_ros.nodes.policy"]


def test_dry_run_only_prints_the_named_nodes_and_refuses_unknown_names(
    committee: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    params = write_params(tmp_path / "graph.yaml", committee)
    assert main([str(params), "--dry-run", "--only", "pacman_sim,pacman_policy_2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split("__node:=")[1].split()[0] for line in lines] == ["pacman_sim", "pacman_policy_2"]
    with pytest.raises(SystemExit) as exit_info:
        main([str(params), "--dry-run", "--only", "pacman_sim,pacman_planner"])
    assert exit_info.value.code == 2
    assert "got ['pacman_planner']" in capsys.readouterr().err


def test_a_namespaced_dry_run_keeps_the_parameter_file_its_commands_name(
    committee: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    params = write_params(tmp_path / "graph.yaml", committee)
    assert main([str(params), "--dry-run", "--namespace", "robot1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    files = {Path(line.split("--params-file ")[1].split()[0]) for line in lines}
    assert len(files) == 1
    (kept,) = files
    assert "/robot1/pacman_sim" in yaml.safe_load(kept.read_text())
    shutil.rmtree(kept.parent)


def grown(committee: Path, tmp_path: Path) -> Path:
    """A copy of the tiny committee grown by one member for 1.0 (member 0's file as the candidate)."""
    from pacman_ros.committee.growth import add_member

    copy = tmp_path / "grown"
    shutil.copytree(committee, copy)
    assert add_member(copy, copy / "members" / "member_0.safetensors", np.array([1.0]), "vel_1.000", 0, "grow_1") == 3
    return copy


def test_a_grown_member_without_a_section_gets_its_node_from_the_committee(committee: Path, tmp_path: Path) -> None:
    """A launcher started on a grown committee starts the grown member's node (pacman-launch again after a
    growth); a member from training still needs its section."""
    params = write_params(tmp_path / "graph.yaml", grown(committee, tmp_path), k=3)
    specs = plan(params)
    assert [s.name for s in specs][-1] == "pacman_policy_3" and specs[-1].extra_args == ["-p", "member:=3"]
    assert specs[-1].managed
    doc = yaml.safe_load(params.read_text())
    doc.pop("pacman_policy_2")
    params.write_text(yaml.safe_dump(doc))
    with pytest.raises(LaunchError, match=r"missing \[2\]"):
        plan(params)


def test_the_follower_names_the_members_the_manifest_gained_and_lost(committee: Path, tmp_path: Path) -> None:
    from pacman_ros.committee.growth import remove_member
    from pacman_ros.tools.launch_growth import ManifestFollower

    copy = grown(committee, tmp_path)
    follower = ManifestFollower(copy, {0, 1, 2})
    assert follower.changes() == ([3], [], "")
    assert follower.changes() == ([], [], ""), "an unchanged manifest is not read again"
    remove_member(copy, 3)
    assert follower.changes() == ([], [3], "")
    (copy / "committee.yaml").write_text("format: nonsense\n")
    gained, lost, broken = follower.changes()
    assert (gained, lost) == ([], []) and "committee.yaml" in broken
    assert follower.changes() == ([], [], ""), "a broken manifest is named once"


def test_composed_folds_the_members_into_one_host_and_keeps_a_grown_one_apart(
    committee: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--composed: one pacman-policies process names the file's members (no node remap, no -p member), in the
    place of the first; a grown member keeps its own process, so that its undo stops that alone."""
    params = write_params(tmp_path / "graph.yaml", grown(committee, tmp_path), k=3)
    specs = composed(plan(params))
    assert [s.name for s in specs] == ["pacman_sim", "pacman_selector", "pacman_policies", "pacman_policy_3"]
    host = specs[2]
    assert host.managed_nodes() == ["pacman_policy_0", "pacman_policy_1", "pacman_policy_2"]
    assert host.command(params)[1:] == [
        "-m",
        "pacman_ros.nodes.policy_host",
        "--members",
        "0",
        "1",
        "2",
        "--ros-args",
        "--params-file",
        str(params),
    ]
    assert specs[3].managed_nodes() == ["pacman_policy_3"] and specs[0].managed_nodes() == []
    assert main([str(params), "--dry-run", "--composed", "--only", "pacman_policies"]) == 0
    assert "--members 0 1 2" in capsys.readouterr().out
    assert main([str(params), "--dry-run", "--composed", "--only", "pacman_policies", "--namespace", "robot1"]) == 0
    (line,) = capsys.readouterr().out.splitlines()  # every member under /robot1, and no node remap
    assert "--members 0 1 2 --ros-args -r __ns:=/robot1 --params-file" in line and "__node" not in line
    shutil.rmtree(Path(line.split("--params-file ")[1].split()[0]).parent)


def test_a_composed_launcher_follows_the_members_its_host_serves(committee: Path, tmp_path: Path) -> None:
    """The members inside pacman_policies count as running: the follower starts a node for a new member only."""
    from pacman_ros.tools.launch import Launcher

    params = write_params(tmp_path / "graph.yaml", committee)
    launcher = Launcher(
        composed(plan(params)), params, max_restarts=0, backoff_s=0, stable_s=1, shutdown_timeout_s=1, follow=committee
    )
    assert launcher.follower is not None and launcher.follower.members == {0, 1, 2}
