"""The robot graph: pacman-launch with the robot bridge in the sim's place, against the stand-in robot.

One launch for the module (the shipped HalfCheetahVel committee, params/halfcheetah_vel_robot.yaml), a
stand-in HalfCheetah speaking only JointState and Odometry out and Float64MultiArray in. The tests run in
order on it: before ~/enable only the start-up safe command; commands after it; a covered target tracked; a
second bridge beside it (its own namespace, reading the same robot) with position targets in another joint
order sent as one-point JointTrajectory messages, max_step, hold_position, the last action in the observation
and ticks on joint_states; a task switch and a checkpoint swap as on the sim; a NaN and a silent sensor
stopping the command with a WARN on /diagnostics; the e-stop; a killed bridge whose restart brings the robot to
safe; a clean stop that leaves the safe command on the robot. Bad sections, a rate off the committee's control
period, an e-stop topic of another type and a controller that declares other joints are refused at configure,
and nothing reaches a controller.
"""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory

from harness.graph import RECORD, REPO, Graph, Probe, collect_lines, wait_until
from pacman_msgs.msg import Action, CommitteeSelection, Observation
from pacman_ros.nodes.qos import CONTROL, EVENTS, LATCHED
from pacman_ros.tools.launch import read_params_file
from pacman_ros.tools.lifecycle_client import LifecycleClient
from pacman_ros.tools.record import FIRST

BRIDGE = "pacman_robot_bridge"
SHIPPED = REPO / "params" / "halfcheetah_vel_robot.yaml"
COMMITTEE = REPO / "committees" / "halfcheetah_vel"
TARGET = 1.5  # covered by member 0 (representative 1.551, epsilon 0.5)
DOC = REPO / "docs" / "robot.md"


def quick_start() -> list[str]:
    """docs/robot.md's quick start: its command lines, without comments and the trailing '&'."""
    block = re.search(r"## 1\. Quick start.*?```bash\n(.*?)```", DOC.read_text(), re.S)
    assert block, "docs/robot.md has a quick start block"
    return [line.split("#")[0].strip().removesuffix("&").strip() for line in block.group(1).splitlines()]


QUICK_START = quick_start()


def doc_line(start: str) -> subprocess.CompletedProcess[str]:
    """Run the quick start's pacman-ctl line that starts with ``start`` (the venv's console command as a module)."""
    line = next(line for line in QUICK_START if line.startswith(start))
    argv = line.split()[1:]
    return subprocess.run(
        [sys.executable, "-m", "pacman_ros.tools.ctl", *argv], cwd=REPO, capture_output=True, text=True, timeout=60
    )


def params_file(path: Path, bridge: dict | None = None, name: str = BRIDGE) -> Path:
    """The shipped robot params file, the committee as an absolute path, the bridge's section changed."""
    doc = yaml.safe_load(SHIPPED.read_text())
    doc["/**"]["ros__parameters"]["committee"] = str(COMMITTEE)
    section = doc.pop(BRIDGE)["ros__parameters"]
    # A generous watchdog: on a loaded 2-core machine a policy or the robot can stall for 100 ms.
    section.update({"stale_periods": 6.0, **(bridge or {})})
    doc[name] = {"ros__parameters": section}
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


class Robot:
    """The stand-in robot's process, and what the test process hears of it."""

    def __init__(self, probe: Probe) -> None:
        self.process = subprocess.Popen(
            [sys.executable, "-m", "harness.standin_robot"],
            cwd=REPO,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        self.commands: list[Float64MultiArray] = []
        self.odometry: list[Odometry] = []
        probe.node.create_subscription(Float64MultiArray, "effort_controller/commands", self.commands.append, EVENTS)
        probe.node.create_subscription(Odometry, "odom", self.odometry.append, EVENTS)

    def velocity_error(self, n: int = 40) -> float:
        """Mean |forward velocity - target| over the last ``n`` odometry messages (2 s at 20 Hz)."""
        recent = self.odometry[-n:]
        return (
            sum(abs(o.twist.twist.linear.x - TARGET) for o in recent) / max(len(recent), 1) if len(recent) == n else 99
        )

    def stop(self) -> None:
        self.process.terminate()
        self.process.wait(timeout=10)


@pytest.fixture(scope="module")
def robot(probe: Probe) -> Iterator[Robot]:
    r = Robot(probe)
    yield r
    r.stop()


@pytest.fixture(scope="module")
def graph(robot: Robot, probe: Probe, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Graph]:
    g = Graph(params_file(tmp_path_factory.mktemp("robot") / "robot.yaml"))
    try:
        g.wait_line(r"\[launch\] .* active; all 4 managed nodes active", 60)
        yield g
    finally:
        probe.close()  # before the graph and the stand-in stop (Probe.close)
        g.kill()


def enable(probe: Probe, on: bool = True, node: str = f"/{BRIDGE}") -> SetBool.Response:
    """~/enable from the test process (the quick start's pacman-ctl line does the same in a process of its own)."""
    client = probe.node.create_client(SetBool, f"{node}/enable")
    assert client.wait_for_service(timeout_sec=20), "the bridge's ~/enable service"
    future = client.call_async(SetBool.Request(data=on))
    wait_until(future.done, 20, "the enable answer")
    probe.node.destroy_client(client)
    return future.result()


def set_fault(probe: Probe, fault: str) -> None:
    future = probe.parameter_client("standin_robot").set_parameters([Parameter("fault", Parameter.Type.STRING, fault)])
    wait_until(future.done, 20, "the stand-in's fault parameter set")
    assert future.result().results[0].successful


def test_the_quick_start_starts_this_graph() -> None:
    """The fixtures start what the quick start's first two lines start (the watchdog more generous: a loaded
    2-core machine can stall a process for 100 ms); the tests below run its pacman-ctl lines."""
    assert QUICK_START[:2] == [
        ".venv/bin/python -m harness.standin_robot",
        ".venv/bin/pacman-launch params/halfcheetah_vel_robot.yaml",
    ]
    assert all(line.startswith(".venv/bin/pacman-ctl ") for line in QUICK_START[2:])


def test_the_shipped_params_file_sets_only_the_bridges_declared_parameters(graph: Graph, probe: Probe) -> None:
    declared = probe.describe(BRIDGE)
    assert all(d.description for name, d in declared.items() if not name.startswith(("use_sim_time", "qos_overrides")))

    def flat(params: dict, prefix: str = "") -> set[str]:
        out: set[str] = set()
        for key, value in params.items():
            out |= flat(value, f"{prefix}{key}.") if isinstance(value, dict) else {prefix + key}
        return out

    assert flat(read_params_file(SHIPPED)[BRIDGE]) <= set(declared)


SAFE = [0.0] * 6  # the shipped file's safe command
JOINTS = ["bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"]  # the stand-in's, the MJCF order


def test_before_enable_only_the_start_up_safe_command_then_commands_flow(
    graph: Graph, probe: Probe, robot: Robot
) -> None:
    graph.wait_line(rf"\[{BRIDGE}\] .*start-up: the inputs are healthy, sent the safe command \(constant\)", 30)
    wait_until(
        lambda: sum(a.member == 0 for a in probe.actions) > 20, 30, "member 0 acting on the bridge's observations"
    )
    status = probe.active_status(BRIDGE)
    assert status["enabled"] == "False"
    # The one command before ~/enable: the safe one, once the inputs were healthy (a controller left holding a
    # dead bridge's command is brought to safe). The probe may have matched the bridge's writer after it.
    assert len(robot.commands) <= 1 and all(list(c.data) == SAFE for c in robot.commands), robot.commands
    done = doc_line(".venv/bin/pacman-ctl enable")
    assert done.returncode == 0 and "enabled: commands on /effort_controller/commands" in done.stdout, done
    wait_until(lambda: len(robot.commands) > 20, 10, "commands on effort_controller/commands")
    assert any(any(abs(x) > 1e-6 for x in c.data) for c in robot.commands[-20:])
    # Each command answers a tick's observation: the status reports how long after the tick it went out.
    mark = len(probe.statuses)
    timed = wait_until(
        lambda: (s := probe.status(BRIDGE, after=mark)) and int(s["input_to_command_samples"]) > 0 and s,
        10,
        "a status with input-to-command latencies",
    )
    p50, p99, most = (float(timed[f"input_to_command_{k}_ms"]) for k in ("p50", "p99", "max"))
    assert 0.0 < p50 <= p99 <= most, timed


def test_a_covered_target_is_tracked(graph: Graph, robot: Robot) -> None:
    # Generous: the committee's member holds 1.5 m/s within about 0.1 on the sim (docs/robot.md measures both).
    wait_until(lambda: robot.velocity_error() < 0.5, 60, f"the robot near {TARGET} m/s")


MODES = "/modes"  # a second bridge beside the graph's: its own namespace, the same robot's absolute topics
DEFAULT_POSE = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]
MAX_STEP = 0.05
TRAJECTORY = "joint_trajectory_controller"  # the second bridge's controller: one-point JointTrajectory positions
ACTION = [0.6, -0.4, 0.2, -0.2, 0.4, -0.6]  # in the policy's order (JOINTS reversed): a distinct target per joint


def modes_section() -> dict:
    """Position targets from the default pose in the policy's joint order as JointTrajectory positions, max_step,
    hold_position, the last action in the observation (in joint_velocities' place: still 17 values), ticks on the
    JointState's arrivals."""
    shipped = yaml.safe_load(SHIPPED.read_text())[BRIDGE]["ros__parameters"]
    observation = merged(
        shipped["observation"],
        {
            "slices": ["root_pose", "joint_positions", "root_velocity", "actions"],
            "root_pose": {"topic": "/odom"},
            "joint_positions": {"topic": "/joint_states", "offset": "default_pose"},
            "root_velocity": {"topic": "/odom"},
            "actions": {"type": "last_action"},
        },
    )
    del observation["joint_velocities"]
    command = {
        "type": "joint_trajectory",
        "controller": TRAJECTORY,
        "trajectory_field": "positions",
        "mode": "position",
        "joints": JOINTS,
        "policy_joints": JOINTS[::-1],
        "scale": 0.5,
        "lower": -1.5,
        "upper": 1.5,
        "max_step": MAX_STEP,
        "safe": "hold_position",
    }
    changes = {"autostart": True, "tick_on": "/joint_states", "default_pose": DEFAULT_POSE, "stale_periods": 20.0}
    return {**shipped, **changes, "observation": observation, "command": command}


class Positions:
    """The positions each recorded JointTrajectory commands (its one point's), as a list of lists: the second
    bridge's commands, read as the Float64MultiArray ones are."""

    def __init__(self, trajectories: list[JointTrajectory]) -> None:
        self.trajectories = trajectories

    def __len__(self) -> int:
        return len(self.trajectories)

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return [list(t.points[0].positions) for t in self.trajectories[index]]
        return list(self.trajectories[index].points[0].positions)


def pose_of(positions: list[float], heard: list[JointState]) -> bool:
    """Whether ``positions`` are exactly the positions of a JointState the robot sent."""
    return any(list(js.position) == positions for js in heard)


def test_position_targets_hold_position_and_the_last_action_on_a_second_bridge(
    graph: Graph, probe: Probe, robot: Robot, tmp_path: Path
) -> None:
    node = probe.node
    joint_states: list[JointState] = []
    trajectories: list[JointTrajectory] = []
    observations: list[Observation] = []
    node.create_subscription(JointState, "/joint_states", joint_states.append, RECORD)
    node.create_subscription(JointTrajectory, f"{MODES}/{TRAJECTORY}/joint_trajectory", trajectories.append, RECORD)
    commands = Positions(trajectories)
    node.create_subscription(Observation, f"{MODES}/sim/observation", observations.append, RECORD)
    selection_pub = node.create_publisher(CommitteeSelection, f"{MODES}/pacman/selection", LATCHED)
    action_pub = node.create_publisher(Action, f"{MODES}/pacman/action", CONTROL)
    doc = yaml.safe_load(params_file(tmp_path / "modes.yaml").read_text())
    del doc[BRIDGE]
    doc[f"{MODES}/{BRIDGE}"] = {"ros__parameters": modes_section()}
    path = tmp_path / "modes.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    log = tmp_path / "modes.log"
    with log.open("wb") as out:
        bridge = subprocess.Popen(
            [sys.executable, "-m", "sim_bridge.robot_bridge", "--ros-args", "-r", f"__ns:={MODES}",
             "--params-file", str(path)],
            cwd=REPO, stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
        )  # fmt: skip
    try:
        # Started: the safe command once its inputs are healthy, hold_position: the pose measured then.
        wait_until(lambda: commands, 60, f"the start-up safe command\n{log.read_text()}")
        assert "ticks on /joint_states at most 20 Hz" in log.read_text()
        assert pose_of(commands[0], joint_states), commands[0]
        # Each tick follows a JointState; the joints relative to the default pose, the last action zero.
        wait_until(lambda: len(observations) > 5, 20, "observations ticked by /joint_states")
        obs = list(observations[-1].observation)
        assert obs[11:17] == [0.0] * 6, "no action sent yet"
        relative = np.array(obs[2:8]) + DEFAULT_POSE
        assert any(np.allclose(relative, js.position, rtol=0, atol=1e-12) for js in joint_states[-20:]), obs
        # Enabled with no actions (the actions are stale): hold_position holds the pose measured at the take-over,
        # tick after tick, while the robot's joints go on moving (the graph's bridge drives it).
        assert enable(probe, node=f"{MODES}/{BRIDGE}").success
        mark = len(commands)
        wait_until(lambda: len(commands) > mark + 5, 20, "the held pose, tick after tick")
        held = commands[mark]
        assert all(c == held for c in commands[mark:]) and pose_of(held, joint_states), held
        assert max(abs(a - b) for a, b in zip(joint_states[-1].position, held)) > 1e-3, "the robot moves"
        # A member's actions: targets from the default pose, each joint its own value put in the controller's
        # order, moved at most max_step per command.
        selection = CommitteeSelection(task_id="vel_1.500", member=0, sequence=1, covered=True)
        selection.parameters = [1.5]
        selection_pub.publish(selection)
        by_joint = dict(zip(JOINTS[::-1], ACTION))
        target = [p + 0.5 * by_joint[j] for j, p in zip(JOINTS, DEFAULT_POSE)]
        answered = -1

        def reached() -> bool:
            nonlocal answered
            if observations and observations[-1].step > answered:
                answered = observations[-1].step
                action_pub.publish(Action(member=0, episode=0, step=answered, action=ACTION))
            return bool(commands) and np.allclose(commands[-1], target, rtol=0, atol=1e-12)

        wait_until(reached, 60, f"the commands at the targets {target}", poll_s=0.005)
        policy = [c for c in commands[mark:] if c != held]
        steps = [max(abs(a - b) for a, b in zip(c, d)) for c, d in zip(policy, policy[1:])]
        assert len(policy) > 2 and max(steps) <= MAX_STEP + 1e-12, steps
        # The observation holds the action last sent, in the policy's order.
        wait_until(lambda: list(observations[-1].observation[11:17]) == ACTION, 20, "the last action observed")
        # The ticking topic falls silent: the ticks go on at rate_hz, the watchdog says so, the pose is held.
        mark = len(commands)
        set_fault(probe, "silent")
        try:
            wait_until(lambda: "input /joint_states: silent for" in log.read_text(), 20, "the watchdog's warning")
            wait_until(lambda: len(commands) > mark + 5, 20, "safe commands while /joint_states is silent")
            assert all(c == commands[-1] for c in commands[-3:]), "the held pose"
        finally:
            set_fault(probe, "none")
        # Each command a one-point JointTrajectory in the controller's joint order, due one control period later.
        period_ns = round(1e9 / float(modes_section()["rate_hz"]))
        assert all(list(t.joint_names) == JOINTS and len(t.points) == 1 for t in trajectories)
        due = {(t.points[0].time_from_start.sec, t.points[0].time_from_start.nanosec) for t in trajectories}
        assert due == {(0, period_ns)}, due
        assert not any(len(t.points[0].velocities) or len(t.points[0].effort) for t in trajectories)
        done = enable(probe, on=False, node=f"{MODES}/{BRIDGE}")
        assert done.success and "the safe command was sent" in done.message
    finally:
        bridge.terminate()
        assert bridge.wait(timeout=20) == 0, log.read_text()[-3000:]
        for entity in (selection_pub, action_pub):
            node.destroy_publisher(entity)


def test_a_task_switch_changes_the_member_that_commands(graph: Graph, probe: Probe, robot: Robot) -> None:
    done = doc_line(".venv/bin/pacman-ctl task --params 0.5")
    assert done.returncode == 0, done
    wait_until(lambda: probe.selections and probe.selections[-1].member == 1, 20, "member 1 selected")
    mark = len(probe.statuses)
    wait_until(lambda: (probe.status(BRIDGE, after=mark) or {}).get("selected_member") == "1", 10, "the bridge on 1")
    mark, sent = len(probe.actions), len(robot.commands)
    wait_until(lambda: sum(a.member == 1 for a in probe.actions[mark:]) > 10, 10, "actions of member 1")
    wait_until(lambda: len(robot.commands) > sent + 10, 10, "commands after the switch")


def test_a_checkpoint_swap_keeps_commands_flowing(graph: Graph, probe: Probe, robot: Robot) -> None:
    result = probe.set_checkpoint(1, str(COMMITTEE / "members" / "member_0.safetensors"))
    assert result.successful, result.reason
    graph.wait_line(r"\[pacman_policy_1\] .*checkpoint swapped", 10)
    sent = len(robot.commands)
    wait_until(lambda: len(robot.commands) > sent + 10, 10, "commands after the swap")


@pytest.mark.parametrize(("fault", "says"), [("nan", "not finite"), ("silent", "silent for")])
def test_a_broken_sensor_stops_the_command_and_says_so(
    graph: Graph, probe: Probe, robot: Robot, fault: str, says: str
) -> None:
    mark = len(probe.statuses)
    set_fault(probe, fault)
    warned = wait_until(
        lambda: [s for s in probe.events(f"{BRIDGE}: watchdog", after=mark) if s.level == b"\x01"],
        10,
        "the watchdog's warning",
    )
    assert "joint_states" in warned[0].message and says in warned[0].message, warned[0].message
    sent = len(robot.commands)
    wait_until(lambda: len(robot.commands) > sent + 3, 10, "commands while the sensor is broken")
    assert all(list(c.data) == SAFE for c in robot.commands[sent:]), "the safe command (zeros) while stale"
    set_fault(probe, "none")
    wait_until(lambda: [s for s in probe.events(f"{BRIDGE}: watchdog", after=mark) if s.level == b"\x00"], 10, "back")
    wait_until(lambda: any(any(x != 0.0 for x in c.data) for c in robot.commands[-5:]), 10, "commands back")


BAD_SECTIONS = {  # the bridge section's keys changed (merged into the shipped section), and the one-line refusal
    "missing-joint": (
        {"observation": {"joint_positions": {"joints": [*JOINTS[:5], "tail"]}}},
        r"no joint tail in the JointState",
    ),
    "wrong-type": (
        {
            "observation": {
                "root_pose": {
                    "type": "imu",
                    "topic": "sim/observation",
                    "fields": ["orientation.pitch", "angular_velocity.y"],
                }
            }
        },
        r"topic /sim/observation carries pacman_msgs/msg/Observation, but the layout reads it as imu",
    ),
    "no-topic": (
        {"observation": {"root_velocity": {"topic": ""}}},
        r"observation.root_velocity.topic: the slice names no topic",
    ),
    "size": (
        {"observation": {"joint_velocities": {"joints": JOINTS[:1]}}},
        r"gives 12 values \(root_pose 2, joint_positions 6, root_velocity 3, joint_velocities 1\).* has 17",
    ),
    "history": ({"observation": {"joint_positions": {"history": 0}}}, r"observation.joint_positions.history is 0"),
    "safe": ({"command": {"safe": "freeze"}}, r"command.safe is 'freeze'"),
    "rate": (
        {"rate_hz": 25.0},
        r"parameter 'rate_hz': rate_hz 25 is 25% off the committee's control period 0.05 s \(20 Hz\)",
    ),
    "tick-on": ({"tick_on": "imu"}, r"parameter 'tick_on': /imu is not a topic of the observation"),
    "estop-type": (
        {"estop_topic": "odom"},
        r"parameter 'estop_topic': topic /odom carries nav_msgs/msg/Odometry, not std_msgs/msg/Bool",
    ),
    # REFUSED_CONTROLLER's node declares the joints in another order. required: auto looks for its node for 2 s
    # only, and on a loaded machine the graph may show it later (auto then leaves the joints unchecked, as it says).
    "controller-joints": (
        {"controller_check": "required"},
        r"command.joints names \[bthigh, bshin, bfoot, fthigh, fshin, ffoot\], but controller refused_controller "
        r"declares joints \[ffoot, fshin, fthigh, bfoot, bshin, bthigh\]: the same joints in another order",
    ),
    "controller-absent": (
        {"command": {"controller": "absent_controller"}, "controller_check": "required", "input_timeout": 5.0},
        r"controller_check is required, but no node /absent_controller \(controller absent_controller\) is in the "
        r"graph within input_timeout 5 s",
    ),
}
REFUSED_CONTROLLER = "refused_controller"  # every bad section commands it (absent_controller aside)


def merged(base: dict, changes: dict) -> dict:
    """``base`` with ``changes`` merged in, mapping by mapping."""
    out = dict(base)
    for key, value in changes.items():
        out[key] = merged(out.get(key, {}), value) if isinstance(value, dict) else value
    return out


@pytest.fixture()
def refused_controller(probe: Probe) -> Iterator[Node]:
    """A node named like a ros2_control controller, declaring its ``joints`` (reversed) as such a controller does:
    a real node in the probe's process, its parameter services on the probe's executor."""
    node = Node(REFUSED_CONTROLLER, context=probe.context)
    node.declare_parameter("joints", JOINTS[::-1])
    probe.executor.add_node(node)
    wait_until(
        lambda: (REFUSED_CONTROLLER, "/") in probe.node.get_node_names_and_namespaces(), 20, "the controller's node"
    )
    yield node
    probe.executor.remove_node(node)
    node.destroy_node()


def run_side_by_side(commands: dict[str, list[str]]) -> dict[str, subprocess.CompletedProcess[str]]:
    """Each command in a process of its own, all at once; their outcomes when all have exited. One still running
    after 60 s fails the test and is killed with the others (a bridge that configured would otherwise live on)."""
    running = {
        name: subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for name, cmd in commands.items()
    }
    done = {}
    try:
        for name, process in running.items():
            out, err = process.communicate(timeout=60)
            done[name] = subprocess.CompletedProcess(commands[name], process.returncode, out, err)
    finally:
        for process in running.values():
            if process.poll() is None:
                process.kill()
                process.wait(timeout=10)
    return done


def test_a_bad_section_is_refused_at_configure_with_its_name_and_nothing_is_sent(
    graph: Graph, probe: Probe, refused_controller: Node, tmp_path: Path
) -> None:
    heard: list[Float64MultiArray] = []
    for controller in (REFUSED_CONTROLLER, "absent_controller"):
        probe.node.create_subscription(Float64MultiArray, f"{controller}/commands", heard.append, EVENTS)
    shipped = yaml.safe_load(SHIPPED.read_text())[BRIDGE]["ros__parameters"]
    commands = {}
    for case, (changes, _) in BAD_SECTIONS.items():
        base = merged(
            shipped, {"autostart": True, "input_timeout": 30.0, "command": {"controller": REFUSED_CONTROLLER}}
        )
        name = f"{BRIDGE}_{case.replace('-', '_')}"
        path = params_file(tmp_path / f"{case}.yaml", merged(base, changes), name=name)
        commands[case] = [sys.executable, "-m", "sim_bridge.robot_bridge", "--ros-args", "-r", f"__node:={name}",
                          "--params-file", str(path)]  # fmt: skip
    cases = list(commands)
    for batch in (cases[:4], cases[4:8], cases[8:]):  # a few at a time: two cores run the graph beside them
        for case, done in run_side_by_side({case: commands[case] for case in batch}).items():
            assert done.returncode == 2, (case, done.stderr)
            refusals = [line for line in done.stderr.splitlines() if "configure failed" in line]
            assert len(refusals) == 1 and re.search(BAD_SECTIONS[case][1], refusals[0]), (case, done.stderr)
    assert not heard, "a refused bridge sent a command"


def test_ctl_status_lifecycle_and_the_recorder_work_on_the_robot_graph(graph: Graph, tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    ctl = [sys.executable, "-m", "pacman_ros.tools.ctl"]
    command = [sys.executable, "-m", "pacman_ros.tools.record", "--out", str(out)]
    record = subprocess.Popen(command, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    assert record.stderr is not None
    said, reader = collect_lines(record.stderr)
    try:
        done = run_side_by_side(
            {
                "status": [*ctl, *next(line for line in QUICK_START if line.endswith("ctl status")).split()[1:]],
                "lifecycle": [*ctl, "lifecycle", BRIDGE],
            }
        )
        # Generous: on a loaded machine the recorder's readers can take seconds to match the writers.
        first = [f"{FIRST} /sim/observation", f"{FIRST} /pacman/action"]
        wait_until(lambda: all(any(f in line for line in said) for f in first), 60, "the recorder's first messages")
        time.sleep(2.0)  # about 40 of each at 20 Hz
        record.send_signal(signal.SIGINT)  # as Ctrl-C: it closes the file
        record.wait(timeout=30)
        reader.join(timeout=10)
    finally:
        if record.poll() is None:
            record.kill()
            record.wait(timeout=10)
    status = done["status"]
    # OK or WARN: processes starting beside the graph on two cores can stall an input past the watchdog, and
    # the bridge says so until it is back (the events in the same output); active and enabled either way.
    assert status.returncode == 0 and re.search(rf"^{BRIDGE} \[(OK|WARN)\]: active, enabled", status.stdout, re.M), done
    assert "not heard" not in status.stderr, status.stderr
    assert done["lifecycle"].returncode == 0 and f"{BRIDGE}: active" in done["lifecycle"].stdout, done
    assert record.returncode == 0, "\n".join(said)
    with out.open("rb") as f:
        topics = [channel.topic for _, channel, _ in make_reader(f).iter_messages()]
    assert topics.count("/sim/observation") > 10 and topics.count("/pacman/action") > 10, set(topics)


def test_disable_sends_the_safe_command_then_nothing(graph: Graph, probe: Probe, robot: Robot) -> None:
    done = doc_line(".venv/bin/pacman-ctl enable --off")
    assert done.returncode == 0 and "disabled: the safe command was sent" in done.stdout, done
    wait_until(lambda: list(robot.commands[-1].data) == SAFE, 20, "the safe command")
    sent = len(robot.commands)
    assert enable(probe).success  # and back, for the next test
    wait_until(lambda: len(robot.commands) > sent + 10, 10, "commands once enabled again")


def flowing(robot: Robot, after: int = 0) -> bool:
    """Policy commands reach the robot (a non-zero one among the last five, from index ``after``)."""
    return any(any(x != 0.0 for x in c.data) for c in robot.commands[max(after, len(robot.commands) - 5) :])


@pytest.fixture(scope="module")
def estop(probe: Probe) -> Iterator[Any]:
    """The e-stop as an operator's button publishes it: std_msgs/Bool, latched; released when the module ends."""
    publisher = probe.node.create_publisher(Bool, "estop", LATCHED)
    yield publisher
    publisher.publish(Bool(data=False))
    probe.node.destroy_publisher(publisher)


def test_the_estop_sends_the_safe_command_at_once_and_holds_enable_off(
    graph: Graph, probe: Probe, robot: Robot, estop: Any
) -> None:
    wait_until(lambda: flowing(robot), 10, "commands flowing")
    wait_until(lambda: estop.get_subscription_count() > 0, 20, "the bridge subscribed to the e-stop")
    lines, sent = len(graph.lines), len(robot.commands)
    estop.publish(Bool(data=True))
    graph.wait_line(rf"\[{BRIDGE}\] .*e-stop on /estop: the safe command sent, disabled", 10, after=lines)
    wait_until(lambda: len(robot.commands) > sent and list(robot.commands[-1].data) == SAFE, 10, "the safe command")
    refused = enable(probe)
    assert not refused.success and "the e-stop on /estop holds (true)" in refused.message, refused.message
    mark = len(probe.statuses)
    status = wait_until(lambda: probe.status(BRIDGE, after=mark), 10, "a status during the e-stop")
    assert (status["estop"], status["enabled"]) == ("True", "False")
    assert list(robot.commands[-1].data) == SAFE, "a command after the e-stop"
    estop.publish(Bool(data=False))
    graph.wait_line(rf"\[{BRIDGE}\] .*e-stop on /estop released", 10, after=lines)
    assert enable(probe).success
    wait_until(lambda: flowing(robot, sent), 10, "commands once enabled again")


def test_a_killed_bridge_is_restarted_and_brings_the_robot_to_safe(graph: Graph, probe: Probe, robot: Robot) -> None:
    """SIGKILL sends nothing: the controller holds the dead bridge's last command until the restarted bridge,
    its inputs healthy, sends the safe command (disabled, as at first)."""
    wait_until(lambda: flowing(robot), 10, "commands flowing")
    lines = len(graph.lines)
    os.kill(graph.pids()[BRIDGE], signal.SIGKILL)
    graph.wait_line(rf"\[launch\] started {BRIDGE}", 20, after=lines)
    graph.wait_line(rf"\[{BRIDGE}\] .*start-up: the inputs are healthy, sent the safe command", 60, after=lines)
    wait_until(lambda: list(robot.commands[-1].data) == SAFE, 10, "the safe command on the robot")
    mark = len(probe.statuses)
    assert probe.active_status(BRIDGE, after=mark)["enabled"] == "False"
    sent = len(robot.commands)
    assert enable(probe).success
    wait_until(lambda: flowing(robot, sent), 20, "commands once enabled again")


def test_a_killed_selector_resumes_the_task_the_bridge_follows(graph: Graph, probe: Probe, robot: Robot) -> None:
    probe.withdraw_task()  # no latched descriptor: the restarted selector must learn the task from the bridge
    selections, lines = len(probe.selections), len(graph.lines)
    os.kill(graph.pids()["pacman_selector"], signal.SIGKILL)
    graph.wait_line(r"\[launch\] started pacman_selector", 10, after=lines)
    resumed = wait_until(lambda: probe.selections[selections:], 30, "the resumed selection")[0]
    assert (resumed.task_id, resumed.member) == ("vel_0.500", 1)
    sent = len(robot.commands)
    wait_until(lambda: len(robot.commands) > sent + 10, 10, "commands after the selector's restart")


def test_deactivate_sends_the_safe_command_and_activate_waits_for_enable(
    graph: Graph, probe: Probe, robot: Robot
) -> None:
    """Deactivate sends the safe command; cleanup and configure take the inputs off the control path and make
    them anew (nodes/hot_path.py), in the same process; activate waits for enable."""
    lifecycle = LifecycleClient(probe.node, BRIDGE)
    pid = graph.pids()[BRIDGE]
    assert lifecycle.ready(20) and lifecycle.transition("deactivate", 20)
    # Sent before the transition's answer, but on another writer: DDS may deliver the answer first (CI saw it).
    wait_until(lambda: list(robot.commands[-1].data) == SAFE, 10, "the safe command on deactivate")
    assert lifecycle.transition("cleanup", 20) and lifecycle.state(20) == "unconfigured"
    assert lifecycle.transition("configure", 40) and lifecycle.state(20) == "inactive", graph.output()[-4000:]
    assert lifecycle.transition("activate", 20) and lifecycle.state(20) == "active"
    assert graph.pids()[BRIDGE] == pid, f"the bridge restarted:\n{graph.output()[-4000:]}"
    assert list(robot.commands[-1].data) == SAFE, "no command until enabled again"
    sent = len(robot.commands)
    assert enable(probe).success
    wait_until(lambda: len(robot.commands) > sent + 10, 10, "commands once enabled again")
    probe.node.destroy_client(lifecycle.get)
    probe.node.destroy_client(lifecycle.change)


def test_stopping_the_graph_leaves_the_safe_command_on_the_robot(graph: Graph, robot: Robot) -> None:
    wait_until(lambda: any(any(x != 0.0 for x in c.data) for c in robot.commands[-5:]), 10, "commands flowing")
    assert graph.stop() == 0, graph.output()[-3000:]
    wait_until(lambda: robot.commands and list(robot.commands[-1].data) == SAFE, 20, "the safe command last")
    assert not math.isnan(robot.odometry[-1].twist.twist.linear.x)
