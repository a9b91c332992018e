"""The Ant-v5 stand-in robot (tests/robot/ant_standin.py) over DDS, heard and commanded by the test probe.

Two stand-ins for the module, started together, each in a namespace of its own: ``/ant`` takes position targets
(its controller's ``joints`` in another order than the robot's, all hips then all ankles as Isaac Lab orders
them, so a target that reached the wrong joint would show), ``/ant_limp`` takes efforts and runs five times
faster than real time (the Ant sinks slowly with zero torque: about 16 s of robot time to settle).

Robot time is counted in ticks (one Odometry message each, 0.05 s); the tests wait for events with generous
timeouts and assert no rates or durations. Heights are measured (the stand-in's docstring): holding, the torso
stands at 0.562 m; with zero torque it settles at 0.372 m, the ankles on their joint stops (0.52 rad).
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from harness.graph import REPO, Probe, wait_until
from pacman_ros.nodes.qos import EVENTS

MJCF_JOINTS = ["hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3", "hip_4", "ankle_4"]
HIPS_THEN_ANKLES = MJCF_JOINTS[0::2] + MJCF_JOINTS[1::2]
INITIAL_POSE = dict(zip(MJCF_JOINTS, [0.0, 1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0], strict=True))  # Ant-v5's init_qpos
ANKLE_STOP = math.radians(30)  # the ankles' joint range starts at 30 degrees (hips: +-30)
TICK_S = 0.05  # robot time per tick (and per Odometry message)
STANDING = 0.50  # m: holding stands at 0.562 (measured); zero torque ends at 0.372
FALLEN = 0.42  # m
TOLERANCE = 0.05  # rad: the PD (kp 100, kd 15) holds the loaded ankles within 0.013 of a target
# One target per joint, each in its joint's range and at least 0.1 from every other (by name).
TARGETS = {"hip_1": 0.1, "hip_2": -0.2, "hip_3": 0.3, "hip_4": -0.4,
           "ankle_1": 0.7, "ankle_2": -0.8, "ankle_3": -0.9, "ankle_4": 1.0}  # fmt: skip
TIMEOUT = 60.0  # s of wall-clock time for any one event: generous for a loaded 2-core machine


class Ant:
    """One stand-in's process, and what the probe hears of it."""

    def __init__(self, probe: Probe, namespace: str, log: Path, params: dict[str, str]) -> None:
        self.probe, self.namespace, self.log = probe, namespace, log
        overrides = [arg for name, value in params.items() for arg in ("-p", f"{name}:={value}")]
        with log.open("wb") as out:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "tests.robot.ant_standin", "--ros-args", "-r", f"__ns:={namespace}",
                 *overrides],
                cwd=REPO,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )  # fmt: skip
        self.joints: list[JointState] = []
        self.imu: list[Imu] = []
        self.odom: list[Odometry] = []
        node = probe.node
        # The probe's close takes these and the command publishers away (harness.graph.Probe.close).
        node.create_subscription(JointState, f"{namespace}/joint_states", self.joints.append, EVENTS)
        node.create_subscription(Imu, f"{namespace}/imu", self.imu.append, EVENTS)
        node.create_subscription(Odometry, f"{namespace}/odom", self.odom.append, EVENTS)

    def wait(self, condition: Callable[[], Any], what: str, timeout_s: float = TIMEOUT) -> Any:
        """wait_until, with the stand-in's log in the failure."""
        try:
            return wait_until(condition, timeout_s, what)
        except AssertionError as err:
            tail = self.log.read_text(errors="replace")[-3000:]
            last = self.positions(self.joints[-1]) if self.joints else {}
            height = self.odom[-1].pose.pose.position.z if self.odom else math.nan
            raise AssertionError(
                f"{err}\nlast joint positions {last}, torso at {height:.3f} m\n"
                f"{self.namespace} (exit {self.process.poll()}):\n{tail}"
            ) from None

    def ticks(self, n: int, after: int) -> list[Odometry]:
        """The ``n`` Odometry messages after index ``after``, once they are all here (n ticks of robot time)."""
        return self.wait(lambda: len(self.odom) >= after + n and self.odom[after : after + n], f"{n} ticks")

    def positions(self, msg: JointState) -> dict[str, float]:
        return dict(zip(msg.name, msg.position, strict=True))

    def command(self, topic: str, values: list[float], until: Callable[[], Any], what: str) -> Any:
        """Publish ``values`` on ``<namespace>/<topic>`` (again every 0.5 s: the robot holds the last one) until
        ``until`` holds."""
        pub = self.probe.node.create_publisher(Float64MultiArray, f"{self.namespace}/{topic}", EVENTS)
        self.wait(lambda: pub.get_subscription_count() > 0, f"the stand-in subscribed to {topic}")
        sent = [0.0]

        def published_and(condition: Callable[[], Any]) -> Any:
            if time.monotonic() - sent[0] > 0.5:
                pub.publish(Float64MultiArray(data=values))
                sent[0] = time.monotonic()
            return condition()

        return self.wait(lambda: published_and(until), what)

    def reset(self) -> Trigger.Response:
        client = self.probe.node.create_client(Trigger, f"{self.namespace}/ant_standin/reset")
        try:
            assert client.wait_for_service(timeout_sec=TIMEOUT), "the stand-in's ~/reset service"
            future = client.call_async(Trigger.Request())
            self.wait(future.done, "the reset answer")
            return future.result()
        finally:
            self.probe.node.destroy_client(client)

    def stop(self) -> int:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)
        return self.process.returncode


@pytest.fixture(scope="module")
def ants(probe: Probe, tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Ant]]:
    logs = tmp_path_factory.mktemp("ant")
    started = {
        "hold": Ant(probe, "/ant", logs / "ant.log", {
            "joints": "[" + ",".join(HIPS_THEN_ANKLES) + "]",
            "kp": "[" + ",".join(["100.0"] * 8) + "]",  # the default gains, as an array in the joints order
        }),
        "limp": Ant(probe, "/ant_limp", logs / "ant_limp.log", {"effort_mode": "true", "rate_hz": "100.0"}),
    }  # fmt: skip
    try:
        yield started
    finally:
        probe.close()  # before the stand-ins stop (Probe.close)
        for ant in started.values():
            ant.stop()


def finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def test_joint_states_imu_and_odometry_arrive_in_the_mjcf_order_with_finite_values(
    ants: dict[str, Ant], probe: Probe
) -> None:
    ant = ants["hold"]
    ant.wait(lambda: len(ant.joints) > 30 and len(ant.imu) > 30 and len(ant.odom) > 30, "the stand-in's messages")
    for msg in ant.joints[-10:]:
        assert list(msg.name) == MJCF_JOINTS
        assert len(msg.position) == len(msg.velocity) == len(msg.effort) == 8
        assert finite(*msg.position, *msg.velocity, *msg.effort)
    for imu in ant.imu[-10:]:
        q = imu.orientation
        assert imu.header.frame_id == "torso" and abs(math.hypot(q.x, q.y, q.z, q.w) - 1.0) < 1e-6
        assert finite(q.w, *(getattr(v, a) for v in (imu.angular_velocity, imu.linear_acceleration) for a in "xyz"))
    # Standing (nearly) still, an accelerometer reads gravity upwards in the torso's frame.
    assert sorted(i.linear_acceleration.z for i in ant.imu[-10:])[5] == pytest.approx(9.81, abs=0.5)
    for odom in ant.odom[-10:]:
        p, t = odom.pose.pose, odom.twist.twist
        assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "torso")
        assert finite(p.position.x, p.position.y, p.position.z, p.orientation.w, t.linear.x, t.angular.z)
    # The controllers declare their joints as ros2_control's do: the given order, and by default the MJCF's.
    hold = parameters(probe, ant, "/ant/position_controller")
    assert (hold["joints"].string_array_value, list(hold["kp"].double_array_value)) == (HIPS_THEN_ANKLES, [100.0] * 8)
    limp = parameters(probe, ant, "/ant_limp/effort_controller")
    assert (limp["joints"].string_array_value, limp["kp"].double_value) == (MJCF_JOINTS, 100.0)
    assert hold["kd"].double_value == limp["kd"].double_value == 15.0


def parameters(probe: Probe, ant: Ant, node: str) -> dict[str, Any]:
    """The controller's joints, kp and kd, as ParameterValues."""
    future = probe.parameter_client(node, TIMEOUT).get_parameters(["joints", "kp", "kd"])
    values = ant.wait(lambda: future.done() and future.result(), f"{node}'s parameters").values
    return dict(zip(["joints", "kp", "kd"], values, strict=True))


def test_holding_the_initial_pose_the_ant_stands(ants: dict[str, Ant]) -> None:
    ant = ants["hold"]
    answer = ant.reset()
    assert answer.success, answer.message
    mark = len(ant.odom) + 2  # a message or two sent before the reset may arrive after its answer
    held = ant.ticks(int(3.0 / TICK_S), after=mark)  # ~3 s of robot time, no command sent
    heights = [o.pose.pose.position.z for o in held]
    assert min(heights) > STANDING, f"the torso sank to {min(heights):.3f} m while holding"
    pose = ant.positions(ant.joints[-1])
    assert all(abs(pose[j] - INITIAL_POSE[j]) < TOLERANCE for j in MJCF_JOINTS), pose


def test_zero_effort_lets_the_ant_sink_onto_its_joint_stops(ants: dict[str, Ant]) -> None:
    ant = ants["limp"]
    mark = len(ant.odom)
    holding = ant.ticks(20, after=mark)[-1].pose.pose.position.z  # hold_on_start: it stands until a command
    assert holding > STANDING, f"{holding:.3f} m while holding"

    def settled_low() -> bool:
        recent = [o.pose.pose.position.z for o in ant.odom[-20:]]  # 1 s of robot time
        return max(recent) < FALLEN and max(recent) - min(recent) < 0.005

    ant.command("effort_controller/commands", [0.0] * 8, settled_low, f"the torso settling below {FALLEN} m")
    assert ant.odom[-1].pose.pose.position.z < holding - 0.1
    last = ant.joints[-1]
    assert list(last.effort) == [0.0] * 8, "zero effort applied"
    ankles = [abs(v) for name, v in ant.positions(last).items() if name.startswith("ankle")]
    assert all(abs(a - ANKLE_STOP) < TOLERANCE for a in ankles), f"ankles at {ankles}, not on their stops"


def test_each_joint_reaches_its_own_position_target(ants: dict[str, Ant]) -> None:
    ant = ants["hold"]

    def on_targets() -> bool:
        recent = [ant.positions(msg) for msg in ant.joints[-5:]]
        return len(recent) == 5 and all(abs(p[j] - TARGETS[j]) < TOLERANCE for p in recent for j in MJCF_JOINTS)

    ant.command(
        "position_controller/commands",
        [TARGETS[j] for j in HIPS_THEN_ANKLES],  # in the controller's joints order
        on_targets,
        f"every joint within {TOLERANCE} rad of its target {TARGETS}",
    )
    effort = dict(zip(ant.joints[-1].name, ant.joints[-1].effort, strict=True))
    assert all(abs(e) < 150.0 for e in effort.values())  # the motors' limit: gear 150 x ctrl 1


def test_reset_brings_the_ant_back_to_its_initial_pose_and_holds_it(ants: dict[str, Ant]) -> None:
    ant = ants["hold"]
    assert ant.reset().success
    mark = len(ant.joints) + 2

    def back() -> bool:
        recent = [ant.positions(msg) for msg in ant.joints[mark:][-5:]]
        return len(recent) == 5 and all(abs(p[j] - INITIAL_POSE[j]) < TOLERANCE for p in recent for j in MJCF_JOINTS)

    ant.wait(back, "the initial pose held after the reset")
    assert ant.odom[-1].pose.pose.position.z > STANDING


def test_the_stand_ins_stop_cleanly_on_sigterm(ants: dict[str, Ant]) -> None:
    for name, ant in ants.items():
        assert ant.stop() == 0, (name, ant.log.read_text(errors="replace")[-3000:])
