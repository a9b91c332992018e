"""The robot graph: pacman-launch with the robot bridge in the sim's place, against the stand-in robot.

One launch for the module (the shipped HalfCheetahVel committee, params/halfcheetah_vel_robot.yaml), a
stand-in HalfCheetah speaking only JointState and Odometry out and Float64MultiArray in. The tests run in
order on it: nothing commanded before ~/enable; commands after it; a covered target tracked; a task switch
and a checkpoint swap as on the sim; a NaN and a silent sensor stopping the command with a WARN on
/diagnostics; a clean stop that leaves the safe command on the robot. Bad layouts are refused at configure.
"""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool

from harness.graph import REPO, Graph, Probe, wait_until
from pacman_ros.nodes.qos import EVENTS
from pacman_ros.tools.launch import read_params_file
from pacman_ros.tools.lifecycle_client import LifecycleClient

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
            [sys.executable, "-m", "tests.robot.standin_robot"],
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
        g.kill()
        probe.withdraw_task()


def enable(probe: Probe) -> SetBool.Response:
    """~/enable from the test process (the quick start's pacman-ctl line does the same in a process of its own)."""
    client = probe.node.create_client(SetBool, f"/{BRIDGE}/enable")
    assert client.wait_for_service(timeout_sec=20), "the bridge's ~/enable service"
    future = client.call_async(SetBool.Request(data=True))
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
        ".venv/bin/python -m tests.robot.standin_robot",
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


def test_nothing_is_commanded_before_enable_then_commands_flow(graph: Graph, probe: Probe, robot: Robot) -> None:
    wait_until(
        lambda: sum(a.member == 0 for a in probe.actions) > 20, 30, "member 0 acting on the bridge's observations"
    )
    status = probe.active_status(BRIDGE)
    assert status["enabled"] == "False"
    assert not robot.commands, "a command reached the robot before ~/enable"
    done = doc_line(".venv/bin/pacman-ctl enable")
    assert done.returncode == 0 and "enabled: commands on /effort_controller/commands" in done.stdout, done
    wait_until(lambda: len(robot.commands) > 20, 10, "commands on effort_controller/commands")
    assert any(any(abs(x) > 1e-6 for x in c.data) for c in robot.commands[-20:])


def test_a_covered_target_is_tracked(graph: Graph, robot: Robot) -> None:
    # Generous: the committee's member holds 1.5 m/s within about 0.1 on the sim (docs/robot.md measures both).
    wait_until(lambda: robot.velocity_error() < 0.5, 60, f"the robot near {TARGET} m/s")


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
    assert all(list(c.data) == [0.0] * 6 for c in robot.commands[sent:]), "the safe command (zeros) while stale"
    set_fault(probe, "none")
    wait_until(lambda: [s for s in probe.events(f"{BRIDGE}: watchdog", after=mark) if s.level == b"\x00"], 10, "back")
    wait_until(lambda: any(any(x != 0.0 for x in c.data) for c in robot.commands[-5:]), 10, "commands back")


JOINTS = ["bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"]
BAD_LAYOUTS = {  # slice -> keys changed, and the refusal
    "missing-joint": ({"joint_positions": {"joints": [*JOINTS[:5], "tail"]}}, r"no joint tail in the JointState"),
    "wrong-type": (
        {
            "root_pose": {
                "type": "imu",
                "topic": "sim/observation",
                "fields": ["orientation.pitch", "angular_velocity.y"],
            }
        },
        r"topic /sim/observation carries pacman_msgs/msg/Observation, but the layout reads it as imu",
    ),
    "no-topic": ({"root_velocity": {"topic": ""}}, r"observation.root_velocity.topic: the slice names no topic"),
    "size": (
        {"joint_velocities": {"joints": JOINTS[:1]}},
        r"gives 12 values \(root_pose 2, joint_positions 6, root_velocity 3, joint_velocities 1\).* has 17",
    ),
}


def run_side_by_side(commands: dict[str, list[str]]) -> dict[str, subprocess.CompletedProcess[str]]:
    """Each command in a process of its own, all at once; their outcomes when all have exited."""
    running = {
        name: subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for name, cmd in commands.items()
    }
    done = {}
    for name, process in running.items():
        out, err = process.communicate(timeout=60)
        done[name] = subprocess.CompletedProcess(commands[name], process.returncode, out, err)
    return done


def test_a_bad_layout_is_refused_at_configure_with_its_name(graph: Graph, tmp_path: Path) -> None:
    commands = {}
    for case, (changes, _) in BAD_LAYOUTS.items():
        doc = yaml.safe_load(SHIPPED.read_text())[BRIDGE]["ros__parameters"]
        for key, value in changes.items():
            doc["observation"][key].update(value)
        name = f"{BRIDGE}_{case.replace('-', '_')}"
        path = params_file(tmp_path / f"{case}.yaml", {**doc, "autostart": True, "input_timeout": 30.0}, name=name)
        commands[case] = [sys.executable, "-m", "sim_bridge.robot_bridge", "--ros-args", "-r", f"__node:={name}",
                          "--params-file", str(path)]  # fmt: skip
    for case, done in run_side_by_side(commands).items():
        assert done.returncode == 2, (case, done.stderr)
        assert re.search(BAD_LAYOUTS[case][1], done.stderr), (case, done.stderr)


def test_ctl_status_lifecycle_and_the_recorder_work_on_the_robot_graph(graph: Graph, tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    ctl = [sys.executable, "-m", "pacman_ros.tools.ctl"]
    done = run_side_by_side(
        {
            "status": [*ctl, *next(line for line in QUICK_START if line.endswith("ctl status")).split()[1:]],
            "lifecycle": [*ctl, "lifecycle", BRIDGE],
            # Generous: on a loaded machine the recorder's readers can take seconds to match the writers.
            "record": [sys.executable, "-m", "pacman_ros.tools.record", "--out", str(out), "--seconds", "15"],
        }
    )
    status = done["status"]
    assert status.returncode == 0 and f"{BRIDGE} [OK]: active, enabled" in status.stdout, done
    assert "not heard" not in status.stderr, status.stderr
    assert done["lifecycle"].returncode == 0 and f"{BRIDGE}: active" in done["lifecycle"].stdout, done
    assert done["record"].returncode == 0, done["record"].stderr
    with out.open("rb") as f:
        topics = [channel.topic for _, channel, _ in make_reader(f).iter_messages()]
    assert topics.count("/sim/observation") > 10 and topics.count("/pacman/action") > 10, set(topics)


def test_disable_sends_the_safe_command_then_nothing(graph: Graph, probe: Probe, robot: Robot) -> None:
    done = doc_line(".venv/bin/pacman-ctl enable --off")
    assert done.returncode == 0 and "disabled: the safe command was sent" in done.stdout, done
    wait_until(lambda: list(robot.commands[-1].data) == [0.0] * 6, 20, "the safe command")
    sent = len(robot.commands)
    assert enable(probe).success  # and back, for the next test
    wait_until(lambda: len(robot.commands) > sent + 10, 10, "commands once enabled again")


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
    lifecycle = LifecycleClient(probe.node, BRIDGE)
    assert lifecycle.ready(20) and lifecycle.transition("deactivate", 20)
    assert list(robot.commands[-1].data) == [0.0] * 6, "the safe command on deactivate"
    assert lifecycle.transition("activate", 20) and lifecycle.state(20) == "active"
    assert list(robot.commands[-1].data) == [0.0] * 6, "no command until enabled again"
    sent = len(robot.commands)
    assert enable(probe).success
    wait_until(lambda: len(robot.commands) > sent + 10, 10, "commands once enabled again")
    probe.node.destroy_client(lifecycle.get)
    probe.node.destroy_client(lifecycle.change)


def test_stopping_the_graph_leaves_the_safe_command_on_the_robot(graph: Graph, robot: Robot) -> None:
    wait_until(lambda: any(any(x != 0.0 for x in c.data) for c in robot.commands[-5:]), 10, "commands flowing")
    assert graph.stop() == 0, graph.output()[-3000:]
    wait_until(lambda: robot.commands and list(robot.commands[-1].data) == [0.0] * 6, 20, "the safe command last")
    assert not math.isnan(robot.odometry[-1].twist.twist.linear.x)
