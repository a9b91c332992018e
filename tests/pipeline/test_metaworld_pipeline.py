"""Meta-World end to end: on three tasks with a tiny budget, text embeddings -> gradient-coverage cover ->
trained committee -> pacman-eval; then the shipped committee's ROS graph, where a task given by description
only ("open the drawer") is embedded by the selector (the real MiniLM model), mapped to a member, and run by
the sim.

Real MuJoCo, real torch, real DDS, the real console entry points in their own processes. The budget
(500 env steps per member, 32x32 networks) proves the wiring, not learning: success stays near 0.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from sensor_msgs.msg import JointState

from harness.graph import RECORD, REPO, Graph, Probe, wait_until
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.nodes.qos import JOINT_STATES_TOPIC

TASKS = ["drawer-open-v3", "drawer-close-v3", "reach-v3"]
BIN = Path(sys.executable).parent
DESCRIPTION = "open the drawer"  # not one of the shipped descriptions: the selector must embed it


def run_cli(name: str, *args: str, timeout_s: float = 120) -> str:
    """Run a console entry point of the venv; its stdout (the test fails with its stderr on a non-zero exit)."""
    done = subprocess.run([str(BIN / name), *args], capture_output=True, text=True, timeout=timeout_s)
    assert done.returncode == 0, f"{name} exited {done.returncode}:\n{done.stderr[-3000:]}"
    return done.stdout


@pytest.fixture(scope="module")
def committee(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """pacman-train on the three tasks: K=2 by gradient coverage of their MiniLM embeddings."""
    out = tmp_path_factory.mktemp("mw3") / "committee"
    summary = json.loads(
        run_cli(
            "pacman-train",
            "--family",
            "metaworld_mt50",
            "--tasks",
            ",".join(TASKS),
            "--k",
            "2",
            "--epsilon",
            "0.06",
            "--method",
            "gradient",
            "--steps",
            "500",
            "--learning-starts",
            "100",
            "--batch-size",
            "32",
            "--hidden",
            "32,32",
            "--threads",
            "1",
            "--device",
            "auto",
            "--out",
            str(out),
            "--no-progress",
            "--json",
        )
    )
    assert summary["coverage"] == 1.0 and summary["uncovered"] == []
    assert all(0.0 <= m["recent_success"] <= 1.0 for m in summary["members"])  # success tracked while training
    return out


def test_cover_and_training_log(committee: Path) -> None:
    manifest = load_manifest(committee)
    assert (manifest.family, manifest.method, manifest.k) == ("metaworld_mt50", "gradient", 2)
    assert [t.task_id for t in manifest.tasks] == TASKS
    clusters = sorted(sorted(m.tasks) for m in manifest.members)
    # drawer-open and drawer-close are 0.095 apart (L-inf), reach is 0.18 from both: the cover pairs the drawers
    assert clusters == [["drawer-close-v3", "drawer-open-v3"], ["reach-v3"]]
    with open(committee / "training_log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert {int(r["member"]) for r in rows} == {0, 1}  # every member finished an episode
    assert all(r["success"] in ("0", "1") and int(r["length"]) == 500 for r in rows)
    assert all(r["task_id"] in manifest.members[int(r["member"])].tasks for r in rows)


def test_eval_reports_success_rates(committee: Path) -> None:
    doc = json.loads(
        run_cli(
            "pacman-eval",
            "--committee",
            str(committee),
            "--tasks",
            ",".join(TASKS),
            "--episodes",
            "1",
            "--json",
            "--no-progress",
        )
    )
    assert [t["task_id"] for t in doc["tasks"]] == TASKS
    manifest = load_manifest(committee)
    for t in doc["tasks"]:
        assert t["covered"] is True
        assert manifest.members[t["selected"]].tasks.count(t["task_id"]) == 1  # selector picks the task's cluster
        for score in (t["selected_score"], t["oracle_score"]):
            assert 0.0 <= score["success_rate"] <= 1.0 and score["episodes"] == 1
    assert 0.0 <= doc["summary"]["selector_success"] <= doc["summary"]["oracle_success"] <= 1.0


def test_the_shipped_committee_runs_as_is_and_switches_task_by_description() -> None:
    """The README's commands: `pacman-launch params/metaworld_mt50.yaml` on the shipped committee, then a task
    given only in words, embedded by the selector, served by the member the shipped cover gives it, and run by
    the sim on the new task's MuJoCo model."""
    manifest = load_manifest(REPO / "committees" / "metaworld_mt50")
    params = REPO / "params" / "metaworld_mt50.yaml"
    probe = Probe()
    joints: list[JointState] = []
    probe.node.create_subscription(JointState, JOINT_STATES_TOPIC, joints.append, RECORD)
    graph = Graph(params)
    try:
        first = wait_until(
            lambda: next((s for s in probe.selections if s.task_id == "reach-v3"), None),
            60,
            "the start-up selection of reach-v3",
        )
        reach = first.member
        assert reach == manifest.select(np.array(first.parameters)).member
        # Both streams recorded: the probe's observation reader may match after the policy's, so actions alone
        # do not say that an observation before the switch is on record.
        wait_until(
            lambda: probe.observations and any(a.member == reach for a in probe.actions),
            30,
            "observations, and actions from the reach member",
        )
        mark_obs, mark_joints = len(probe.observations), len(joints)

        probe.publish_task(description=DESCRIPTION)
        sel = wait_until(
            lambda: next((s for s in probe.selections if s.sequence > first.sequence), None),
            60,
            "a selection for the description (the selector loads MiniLM)",
        )
        assert sel.task_id == "drawer-open-v3"
        embedding = np.array(sel.parameters)
        assert embedding.shape == (384,)
        expected = manifest.select(embedding)  # the selector used the committee's own cover on the new embedding
        assert (sel.member, sel.covered) == (expected.member, expected.covered)
        assert sel.distance == pytest.approx(expected.distance)

        # the sim swapped the MuJoCo model: a fresh episode whose joint states carry the drawer's slide joint
        result = wait_until(
            lambda: next((e for e in probe.episodes if e.task_id == "drawer-open-v3"), None),
            60,
            "a finished drawer-open-v3 episode",
        )
        assert result.member == sel.member and result.length == 500 and result.success in (True, False)
        # Each topic has its own reader queue: the episode result may arrive before the last joint states.
        wait_until(
            lambda: any("goal_slidey" in j.name for j in joints[mark_joints:]), 120, "joint states of the drawer model"
        )
        assert all("goal_slidey" not in j.name for j in joints[:mark_joints])
        after = probe.observations[mark_obs:]
        new_episode = max(o.episode for o in after)
        assert new_episode > probe.observations[mark_obs - 1].episode
        assert all(len(o.observation) == 39 and np.isfinite(o.observation).all() for o in after)
        wait_until(  # the action stream has its own reader queue: it may lag, or have lost that episode
            lambda: any(a.member == sel.member and a.episode >= new_episode for a in probe.actions),
            30,
            "actions of the new episode from the description's member",
        )
        probe.close()  # before the graph stops (Probe.close)
        assert graph.stop() == 0, graph.output()[-3000:]
    finally:
        probe.close()
        graph.kill()
