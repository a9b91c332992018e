"""Managed policy nodes (issue 17) on a real graph: pacman-launch brings them to active, pacman-ctl lifecycle
drives them by hand, an inactive selected member is covered by the sim's watchdog and named by the selector,
cleanup drops the weights and a failed configure says why (a managed policy that cannot configure at launch:
tests/graph/test_graph_config_error.py, where no other graph runs)."""

from __future__ import annotations

import shutil
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState

from harness.graph import Graph, Probe, alive, serving_graph, wait_until, write_params
from tests.support.commands import lifecycle

MANAGED = {k: {"autostart": False} for k in range(3)}  # as params/*.yaml: the launcher configures and activates


@pytest.fixture(scope="module")
def graph(committee: Path, tmp_path_factory: pytest.TempPathFactory, probe: Probe) -> Iterator[Graph]:
    params = write_params(
        tmp_path_factory.mktemp("lifecycle") / "graph.yaml",
        committee,
        sim={"mode": "realtime", "rate_hz": 50.0, "watchdog_timeout": 0.5, "allow_rate_mismatch": True},
        policies=MANAGED,
    )
    with serving_graph(params, probe) as g:
        yield g
        probe.close()  # before the graph stops (Probe.close)


def test_the_launcher_brings_every_policy_to_active(graph: Graph) -> None:
    graph.wait_line(r"\[launch\] pacman_policy_\d active; all 3 managed nodes active", 30)
    for k in range(3):
        state = lifecycle(f"pacman_policy_{k}")
        assert state.returncode == 0 and state.stdout.strip() == f"pacman_policy_{k}: active", state


def test_an_inactive_selected_member_is_covered_by_the_watchdog_and_named(graph: Graph, probe: Probe) -> None:
    wait_until(lambda: probe.selections and probe.selections[-1].member == 1, 10, "member 1 selected")
    statuses = len(probe.statuses)
    done = lifecycle("pacman_policy_1", "deactivate")
    assert done.returncode == 0 and "active -> inactive" in done.stdout, (done, graph.output()[-3000:])
    fired = wait_until(
        lambda: [s for s in probe.events("pacman_sim: watchdog", after=statuses) if s.level == b"\x01"],
        10,
        "the watchdog warning",
    )
    assert "applying the safe action (zeros)" in fired[0].message
    status = wait_until(
        lambda: (s := probe.status("pacman_selector", after=statuses)) and s["inactive_members"] == "1" and s,
        10,
        "the selector naming member 1 inactive",
    )
    assert status["member"] == "1"
    mark = len(probe.actions)
    wait_until(lambda: len(probe.observations) > 0, 20, "observations")
    refused = lifecycle("pacman_policy_1", "deactivate")
    assert refused.returncode == 1 and "refused 'deactivate', still inactive" in refused.stderr, refused
    assert not any(a.member == 1 for a in probe.actions[mark:])
    assert lifecycle("pacman_policy_1", "activate").returncode == 0
    back = wait_until(
        lambda: [s for s in probe.events("pacman_sim: watchdog", after=statuses) if s.level == b"\x00"],
        10,
        "actions to come back",
    )
    assert "actions from member 1 are back" in back[0].message


def test_cleanup_drops_the_weights_and_a_failed_configure_says_why(graph: Graph, probe: Probe, committee: Path) -> None:
    assert lifecycle("pacman_policy_0", "deactivate").returncode == 0
    assert lifecycle("pacman_policy_0", "cleanup").returncode == 0
    mark = len(probe.statuses)
    status = wait_until(lambda: probe.status("pacman_policy_0", after=mark), 20, "a status of member 0")
    assert status["lifecycle_state"] == "unconfigured" and status["sha256"] == "", status
    member = committee / "members" / "member_0.safetensors"
    kept = member.with_suffix(".kept")
    shutil.copy(member, kept)
    try:
        member.write_bytes(member.read_bytes()[:100])
        failed = lifecycle("pacman_policy_0", "configure")
        assert failed.returncode == 1, failed
        assert "refused 'configure', still unconfigured: configure failed: parameter 'checkpoint'" in failed.stderr
        assert "truncated" in failed.stderr, failed.stderr
    finally:
        shutil.move(kept, member)
    assert "unconfigured -> inactive" in lifecycle("pacman_policy_0", "configure").stdout
    assert "inactive -> active" in lifecycle("pacman_policy_0", "activate").stdout


def test_an_unavailable_transition_id_is_refused_and_the_node_lives(graph: Graph, probe: Probe) -> None:
    """`ros2 service call /pacman_policy_2/change_state` with configure's id on an active node: success false,
    the same process, still active (rclpy alone raises inside the node's service callback and it dies)."""
    before = graph.pids()["pacman_policy_2"]
    client = probe.node.create_client(ChangeState, "/pacman_policy_2/change_state")
    try:
        assert client.wait_for_service(timeout_sec=10)
        future = client.call_async(ChangeState.Request(transition=Transition(id=Transition.TRANSITION_CONFIGURE)))
        wait_until(future.done, 10, "the change_state answer")
        assert future.result().success is False
    finally:
        probe.node.destroy_client(client)
    time.sleep(1.0)  # a node that died would be restarted by the launcher under a new pid
    assert alive(before) and graph.pids()["pacman_policy_2"] == before
    state = lifecycle("pacman_policy_2")
    assert state.stdout.strip() == "pacman_policy_2: active", state
