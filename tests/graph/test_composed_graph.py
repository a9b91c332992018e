"""pacman-launch --composed on a real graph: one process (pacman-policies) serves the three members, each still its
own managed node over DDS: brought to active by the launcher, driven by pacman-ctl lifecycle, switched to by the
selector, its checkpoint swapped alone, and the whole process restarted by the launcher when it dies."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from harness.graph import REPO, Graph, Probe, alive, serving_graph, wait_until, write_params
from pacman_ros.nodes.names import POLICY_HOST
from pacman_ros.nodes.wire import stamp_seconds
from tests.support.commands import lifecycle, pacman_ctl

MANAGED = {k: {"autostart": False} for k in range(3)}  # as params/*.yaml: the launcher configures and activates


@pytest.fixture(scope="module")
def graph(committee: Path, tmp_path_factory: pytest.TempPathFactory, probe: Probe) -> Iterator[Graph]:
    params = write_params(
        tmp_path_factory.mktemp("composed") / "graph.yaml",
        committee,
        sim={"mode": "realtime", "rate_hz": 50.0, "watchdog_timeout": 0.5, "allow_rate_mismatch": True},
        policies=MANAGED,
    )
    with serving_graph(params, probe, "--composed") as g:
        yield g
        probe.close()  # before the graph stops (Probe.close)


def test_one_process_serves_every_member_as_its_own_managed_node(graph: Graph, probe: Probe) -> None:
    graph.wait_line(r"\[launch\] pacman_policy_\d active; all 3 managed nodes active", 60)
    pids = graph.pids()
    assert POLICY_HOST in pids and not any(name.startswith("pacman_policy_") for name in pids), pids
    for k in range(3):
        state = lifecycle(f"pacman_policy_{k}")
        assert state.returncode == 0 and state.stdout.strip() == f"pacman_policy_{k}: active", state
        status = probe.active_status(f"pacman_policy_{k}")
        assert status["member"] == str(k) and status["sha256"], status
    # The host sends its members' statuses in one DiagnosticArray; pacman-ctl status hears every member in it.
    shown = pacman_ctl("status")
    assert shown.returncode == 0 and "not heard" not in shown.stderr, shown
    assert all(f"pacman_policy_{k}" in shown.stdout for k in range(3)), shown.stdout


def switch_to(probe: Probe, velocity: float, member: int) -> None:
    """Publish the task and wait until ``member`` acts; every action stamped 0.2 s after the selection is its own
    (the old member's last actions may arrive after the selection)."""
    probe.publish_task(parameters=[velocity])
    selection = wait_until(
        lambda: probe.selections and probe.selections[-1].member == member and probe.selections[-1],
        30,
        f"member {member} selected",
    )
    settled = stamp_seconds(selection.header.stamp) + 0.2

    def later() -> list[int]:
        return [a.member for a in probe.actions if stamp_seconds(a.header.stamp) > settled]

    wait_until(lambda: len(later()) >= 20, 30, f"20 actions after member {member} was selected")
    assert set(later()) == {member}


def test_a_task_switch_moves_the_actions_to_the_new_member(graph: Graph, probe: Probe) -> None:
    switch_to(probe, 2.5, 2)
    switch_to(probe, 1.5, 1)


def test_a_checkpoint_swap_reaches_its_member_alone(
    graph: Graph, probe: Probe, committee: Path, tmp_path: Path
) -> None:
    before = {k: probe.active_status(f"pacman_policy_{k}")["sha256"] for k in range(3)}
    refused = probe.set_checkpoint(0, str(tmp_path / "nowhere.safetensors"))
    assert not refused.successful and "outside the allowed checkpoint directories" in refused.reason
    other = committee / "members" / "member_2.safetensors"
    done = probe.set_checkpoint(0, str(other))
    assert done.successful, done.reason
    mark = len(probe.statuses)
    swapped = wait_until(
        lambda: (s := probe.status("pacman_policy_0", after=mark)) and s["swaps"] == "1" and s, 30, "member 0 swapped"
    )
    assert swapped["sha256"] == before[2] != before[0]
    for k in (1, 2):
        assert probe.active_status(f"pacman_policy_{k}", after=mark)["sha256"] == before[k]
    assert probe.set_checkpoint(0, "members/member_0.safetensors").successful  # back, for the tests after


def test_a_member_deactivated_by_hand_stands_aside_while_the_selected_one_acts(graph: Graph, probe: Probe) -> None:
    wait_until(lambda: probe.selections and probe.selections[-1].member == 1, 30, "member 1 selected")
    done = lifecycle("pacman_policy_0", "deactivate")
    assert done.returncode == 0 and "active -> inactive" in done.stdout, (done, graph.output()[-3000:])
    mark = len(probe.actions)
    wait_until(lambda: sum(a.member == 1 for a in probe.actions[mark:]) >= 20, 30, "member 1 still acting")
    assert lifecycle("pacman_policy_0").stdout.strip() == "pacman_policy_0: inactive"
    assert "inactive -> active" in lifecycle("pacman_policy_0", "activate").stdout


def test_a_killed_host_is_restarted_with_every_member_active_again(graph: Graph, probe: Probe) -> None:
    host = graph.pids()[POLICY_HOST]
    lines = len(graph.lines)
    os.killpg(host, signal.SIGKILL)
    graph.wait_line(rf"\[launch\] {POLICY_HOST} exited with code -9: restarting it", 30, after=lines)
    graph.wait_line(r"all 3 managed nodes active", 120, after=lines)
    assert not alive(host) and graph.pids()[POLICY_HOST] != host
    mark = len(probe.actions)
    wait_until(lambda: sum(a.member == 1 for a in probe.actions[mark:]) >= 20, 60, "member 1 acting again")


@pytest.mark.parametrize(
    ("arguments", "says"),
    [
        (["--members", "0", "0"], "--members 0 0: expected member indices (0, 1, ...), each once"),
        (["--members", "1", "-1"], "--members 1 -1: expected member indices"),
        (["--members", "0", "--ros-args", "-r", "__node:=solo"], "no -r __node:=... remap"),
        (["--members", "3"], "parameter 'member' is 3, but the committee has 3 members"),
    ],
)
def test_a_host_refuses_members_it_cannot_serve_in_one_line(committee: Path, arguments: list[str], says: str) -> None:
    ros = [] if "--ros-args" in arguments else ["--ros-args"]
    done = subprocess.run(
        [sys.executable, "-m", "pacman_ros.nodes.policy_host", *arguments, *ros, "-p", f"committee:={committee}"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and says in done.stderr, done
