"""ROS 2 conventions a Jazzy user expects (issue 32), on one lock-step graph under /conv started from a params file
that lives with other nodes' sections, addresses the sim with a wildcard key, names its committee relative to
the file and turns on use_sim_time: a select_task service that answers, /diagnostics for monitoring only (absolute,
the namespace in the status names), simulated time on /clock and in the stamps, joint_states relative, and a
publisher's QoS overridden from the file. (Sim time off stays wall time: every other graph test stamps by it.)"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from harness.graph import REPO, Graph, Probe, wait_until
from pacman_msgs.msg import TaskDescriptor
from pacman_msgs.srv import SelectTask
from pacman_ros.nodes.qos import CLOCK, CLOCK_TOPIC, SELECT_TASK_SERVICE
from pacman_ros.tools.launch_plan import plan, read_params_file

NS = "conv"
DT_NS = 50_000_000  # HalfCheetah's control step, 0.05 s of simulated time
WALL_EPOCH_S = 1e9  # any wall-clock stamp is past this; simulated time since the sim started is far below
OVERRIDE = f"qos_overrides./{NS}/joint_states.publisher.reliability"


def write_shared_params(directory: Path, committee: Path) -> Path:
    doc = {
        "/**": {"ros__parameters": {"committee": os.path.relpath(committee, directory), "use_sim_time": True}},
        "/**/pacman_sim": {
            "ros__parameters": {
                "family": "halfcheetah_vel",
                "mode": "lockstep",
                "qos_overrides": {f"/{NS}/joint_states": {"publisher": {"reliability": "best_effort"}}},
            }
        },
        "pacman_selector": {"ros__parameters": {"task_id": "vel_1.500"}},
        **{f"pacman_policy_{k}": {"ros__parameters": {"member": k}} for k in range(3)},
        "robot_state_publisher": {"ros__parameters": {"robot_description": "<robot name='cheetah'/>"}},
        "/other_robot/pacman_sim": {"ros__parameters": {"seed": 3}},
    }
    path = directory / "robot.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def robot(tmp_path_factory: pytest.TempPathFactory, committee: Path) -> Iterator[tuple[Graph, Probe]]:
    params = write_shared_params(tmp_path_factory.mktemp("conventions"), committee)
    probe = Probe(namespace=f"/{NS}")
    graph = Graph(params, "--namespace", NS)
    try:
        wait_until(lambda: any(a.member == 1 for a in probe.actions[-20:]), 60, f"member 1 acting\n{graph.output()}")
        yield graph, probe
    finally:
        probe.close()  # before the graph stops (Probe.close)
        graph.kill()


def test_the_params_file_lives_with_other_nodes_and_names_its_committee_relative_to_itself(
    robot: tuple[Graph, Probe], committee: Path
) -> None:
    graph, _ = robot
    graph.wait_line(r"ignoring the sections of other nodes: robot_state_publisher, /other_robot/pacman_sim", 10)
    with open(f"/proc/{graph.pids()['pacman_sim']}/cmdline") as f:  # the file the launcher gave the sim
        command = f.read().split("\0")
    doc = yaml.safe_load(Path(command[command.index("--params-file") + 1]).read_text())
    assert doc["/**"]["ros__parameters"]["committee"] == str(committee.resolve())
    assert doc[f"/{NS}/pacman_sim"]["ros__parameters"]["mode"] == "lockstep"


def test_a_file_of_several_robots_plans_only_this_graph_s_nodes(tmp_path: Path, committee: Path) -> None:
    params = write_shared_params(tmp_path, committee)
    names = [s.name for s in plan(params, f"/{NS}")]
    assert names == ["pacman_sim", "pacman_selector", "pacman_policy_0", "pacman_policy_1", "pacman_policy_2"]
    assert read_params_file(params, "/other_robot")["pacman_sim"]["seed"] == 3  # that robot's own section


def test_select_task_answers_with_the_selection_or_the_reason(robot: tuple[Graph, Probe]) -> None:
    _, probe = robot
    client = probe.node.create_client(SelectTask, SELECT_TASK_SERVICE)
    try:
        assert client.wait_for_service(timeout_sec=20), f"/{NS}/{SELECT_TASK_SERVICE}"

        def ask(**descriptor: object) -> SelectTask.Response:
            future = client.call_async(SelectTask.Request(descriptor=TaskDescriptor(**descriptor)))
            wait_until(future.done, 20, "the select_task answer")
            return future.result()

        good = ask(parameters=[2.5])
        assert good.accepted and good.reason == "", good
        assert (good.selection.member, good.selection.task_id, list(good.selection.parameters)) == (
            2,
            "vel_2.500",
            [2.5],
        )
        bad = ask(task_id="vel_9.000")
        assert not bad.accepted and "must lie in [0.0, 3.0]" in bad.reason, bad
        assert bad.selection.sequence == good.selection.sequence, "the selection stays"
        wait_until(  # the latched topic may reach this process after the service's answer
            lambda: probe.selections and probe.selections[-1].sequence == good.selection.sequence,
            20,
            "the good selection on the topic",
        )
    finally:
        probe.node.destroy_client(client)


def test_lock_step_stamps_are_simulated_time_from_the_sim_s_clock(robot: tuple[Graph, Probe]) -> None:
    _, probe = robot
    ticks: list[Clock] = []
    probe.node.create_subscription(Clock, CLOCK_TOPIC, ticks.append, CLOCK)
    wait_until(lambda: len(ticks) > 5, 20, "/clock")
    assert all(0 <= t.clock.sec < WALL_EPOCH_S for t in ticks)
    mark = len(probe.episodes)
    result = wait_until(lambda: probe.episodes[mark:], 60, "an episode result")[0]
    stamps = [
        ("episode", result.header.stamp),
        *(("observation", o.header.stamp) for o in probe.observations[-20:]),
        *(("action", a.header.stamp) for a in probe.actions[-20:]),
        ("selection", probe.selections[-1].header.stamp),
    ]
    assert all(0 <= stamp.sec < WALL_EPOCH_S for _, stamp in stamps), stamps
    assert result.header.stamp.sec > 0, "an episode takes simulated time"
    assert all((o.header.stamp.sec * 10**9 + o.header.stamp.nanosec) % DT_NS == 0 for o in probe.observations[-20:])


def test_diagnostics_are_absolute_for_monitoring_and_no_node_reads_them(
    robot: tuple[Graph, Probe], probe: Probe
) -> None:
    _, mine = robot
    mark = len(probe.statuses)  # the root namespace's probe sees this robot's statuses, by their names
    for node in ("pacman_sim", "pacman_selector", "pacman_policy_1"):
        wait_until(lambda: any(s.name == f"{NS}/{node}" for s in probe.statuses[mark:]), 10, f"{NS}/{node}")
    assert mine.status("pacman_sim")["mode"] == "lockstep"
    readers = {info.node_name for info in probe.node.get_subscriptions_info_by_topic("/diagnostics")}
    assert not {name for name in readers if name.startswith("pacman_") and "probe" not in name}, readers


def test_joint_states_are_relative_and_a_publisher_takes_a_qos_override(robot: tuple[Graph, Probe]) -> None:
    _, probe = robot
    publishers = wait_until(
        lambda: probe.node.get_publishers_info_by_topic(f"/{NS}/joint_states"), 10, "a joint_states publisher"
    )
    assert [(p.node_name, p.qos_profile.reliability) for p in publishers] == [
        ("pacman_sim", ReliabilityPolicy.BEST_EFFORT)
    ]
    (observations,) = probe.node.get_publishers_info_by_topic(f"/{NS}/sim/observation")
    assert observations.qos_profile.reliability == ReliabilityPolicy.RELIABLE
    descriptor = probe.describe("pacman_sim")[OVERRIDE]
    assert descriptor.read_only and descriptor.description, descriptor


def test_a_real_time_sim_refuses_use_sim_time(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "sim_bridge.node", "--ros-args", "-p", "mode:=realtime", "-p", "use_sim_time:=true"],
        cwd=tmp_path,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and "use_sim_time" in done.stderr + done.stdout, done


def test_a_real_time_sim_refuses_a_rate_off_its_envs_control_period(tmp_path: Path) -> None:
    def sim(*params: str) -> subprocess.CompletedProcess[str]:
        args = [a for p in ("mode:=realtime", *params) for a in ("-p", p)]
        return subprocess.run(
            [sys.executable, "-m", "sim_bridge.node", "--ros-args", *args],
            cwd=tmp_path,
            env=dict(os.environ, PYTHONPATH=str(REPO)),
            capture_output=True,
            text=True,
            timeout=60,
        )

    done = sim("rate_hz:=50.0")  # HalfCheetah's members act every 0.05 s: 20 Hz
    out = done.stderr + done.stdout
    assert done.returncode == 2 and "rate_hz 50 is 150% off the env's dt 0.05 s (20 Hz)" in out, out
    assert "allow_rate_mismatch" in out
