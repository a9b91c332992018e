"""The ant_velocity committee on the Ant-v5 stand-in robot, over DDS: tests/robot/ant_standin.py beside
``pacman-launch examples/ant_velocity/ant_robot.yaml`` (the robot bridge, the selector, the committee's two
policy nodes), one launch for the module; the test process's probe records what goes over the wire.

The params file is a copy of the shipped one in tmp_path, changed only where a test needs it: the committee as an
absolute path (the shipped file names it relative to itself), ``tick_on: joint_states`` (each observation follows
one stand-in tick instead of the bridge's own timer), a selector that starts on vel_0.200 (so that setting 0.5
shows in the observation), a ramp on enable (``command.ramp_s``), and a generous watchdog and input timeout (a
loaded 2-core machine stalls a process for 100 ms; the stand-in and the graph start at once).

What is checked, in order (the tests share the graph and run in this order):

- (a) the bridge's observations are the training environment's: every observation after ``~/enable``, its three
  frames included, is rebuilt from the recorded JointState, Imu and Odometry messages, the task and the recorded
  last actions by the plugin's own observation code (``pacman_ant_velocity.env.robot_config`` and
  ``ObservationBuilder``, the path the environment's ``_observe`` takes), to 1e-9; the environment itself, put in
  the state those messages describe, gives each newest frame; the history (3 frames, oldest first, filled at
  enable) and the velocity command mid-vector are where the layout says. Which frames are one state of the robot,
  and why not all: see ``test_the_bridges_observations_are_the_training_environments``.
- (b) each joint gets its own target: every command on position_controller/commands after enable is
  ``clip(default_pose + 0.5 * action, lower, upper)`` of one recorded Action of the selected member, the action's
  policy order (hips, then ankles) permuted into the controller's MJCF order, within the limits; over the first
  ``command.ramp_s`` (1 s) blended from the pose measured at enable: ``start + alpha * (target - start)``, alpha
  rising from near 0 to 1, then the targets themselves.
- (c) disabled, the safe command (hold_position) holds the pose measured then and the Ant stands: over 3 s of robot
  time the torso stays above tests/robot/test_ant_standin.py's FALLEN height and settles (its last second steady),
  where that module's ``test_zero_effort_lets_the_ant_sink_onto_its_joint_stops`` shows zero effort letting it sink
  below FALLEN. How high it settles depends on the gait's pose at disable (0.50-0.56 m measured).
- (d) the e-stop (std_msgs/Bool on ``estop``, latched): true sends the hold command at once and disables, enable is
  refused while it holds, false lets enable command again.
- (e) a SIGKILLed bridge, restarted by the launcher, holds the Ant where it stands once its inputs are healthy.
- (f) a bridge at 25 Hz, off the committee's control period, is refused at configure with both numbers.

Robot time is counted in stand-in ticks (one Odometry message each, 0.05 s); the tests wait for events with
generous timeouts and assert no rates, latencies or durations.
"""

from __future__ import annotations

import bisect
import os
import re
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Bool, Float64MultiArray
from std_srvs.srv import SetBool

from harness.examples import install_example
from harness.graph import RECORD, REPO, Graph, Probe, wait_until
from pacman_msgs.msg import Action, Observation, TaskDescriptor
from pacman_msgs.srv import SelectTask
from pacman_ros.nodes.qos import LATCHED, SELECT_TASK_SERVICE
from tests.robot.test_ant_family import FRAME, SLICES  # one frame of ant_robot.yaml's layout, term by term
from tests.robot.test_ant_standin import FALLEN, HIPS_THEN_ANKLES, MJCF_JOINTS, TICK_S, TOLERANCE

BRIDGE = "pacman_robot_bridge"
EXAMPLE = REPO / "examples" / "ant_velocity"
PARAMS = EXAMPLE / "ant_robot.yaml"
COMMITTEE = EXAMPLE / "committee"
TIMEOUT = 60.0  # s of wall-clock time for any one event: generous for a loaded 2-core machine
START_TASK, TASK = 0.2, 0.5  # the selector starts on member 1's side; pacman-ctl task --params 0.5 moves it
WINDOW = 60  # observations recorded after enable (3 s of robot time)
HOLD_TICKS = int(3.0 / TICK_S)  # robot time the disabled Ant must keep standing on the hold
ATOL = 1e-9
RAMP_S = 1.0  # command.ramp_s of the module's bridge: 20 ticks of robot time
SHIPPED = yaml.safe_load(PARAMS.read_text())[BRIDGE]["ros__parameters"]
COMMAND = SHIPPED["command"]
DEFAULT = np.array([SHIPPED["default_pose"][j] for j in MJCF_JOINTS])  # the controller's (MJCF) order
LOWER, UPPER = np.array(COMMAND["lower"]), np.array(COMMAND["upper"])
SCALE = float(COMMAND["scale"])
POLICY_INDEX = np.array([HIPS_THEN_ANKLES.index(j) for j in MJCF_JOINTS])  # action[POLICY_INDEX]: MJCF order
# Where each slice sits in a frame, by the layout (one frame: 34 values; the observation: 3 frames, oldest first).
OFFSET = dict(zip(SLICES, np.cumsum([0, *SLICES.values()])[:-1].tolist()))


def part(frame: np.ndarray, name: str) -> np.ndarray:
    return frame[OFFSET[name] : OFFSET[name] + SLICES[name]]


def frames(obs: Observation) -> np.ndarray:
    return np.array(obs.observation).reshape(3, FRAME)


def target(action: Any, order: np.ndarray = POLICY_INDEX) -> np.ndarray:
    """The command the file's mapping gives an action (policy order), written out again here: controller order."""
    return np.clip(DEFAULT + SCALE * np.asarray(action)[order], LOWER, UPPER)


def stamp_ns(msg: Any) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def install_family() -> Any:
    """The plugin installed as tests/robot/test_ant_family.py installs it (harness/examples.py: offline, under the
    venv's lock, once): the graph's nodes load the family by its entry point. Then the family from the registry."""
    install_example(EXAMPLE)
    from pacman_ros.tasks import registry

    return registry.get_family("ant_velocity")


def params_copy(path: Path) -> Path:
    """The shipped ant_robot.yaml, changed only as the module docstring says."""
    doc = yaml.safe_load(PARAMS.read_text())
    doc["/**"]["ros__parameters"]["committee"] = str(COMMITTEE)
    section = doc[BRIDGE]["ros__parameters"]
    section.update({"tick_on": "joint_states", "stale_periods": 6.0, "input_timeout": 30.0})
    section["command"]["ramp_s"] = RAMP_S
    doc["pacman_selector"]["ros__parameters"]["task_id"] = f"vel_{START_TASK:.3f}"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


class AntGraph:
    """The stand-in, the launched graph, and what the probe records of the robot's side."""

    def __init__(self, probe: Probe, tmp: Path) -> None:
        self.probe = probe
        self.observed = len(probe.observations)  # what came before is not this graph's
        node = probe.node
        self.joints: list[JointState] = []
        self.imu: list[Imu] = []
        self.odom: list[Odometry] = []
        self.commands: list[Float64MultiArray] = []
        # Before the stand-in starts: from its first messages on. The probe's close takes them away.
        node.create_subscription(JointState, "joint_states", self.joints.append, RECORD)
        node.create_subscription(Imu, "imu", self.imu.append, RECORD)
        node.create_subscription(Odometry, "odom", self.odom.append, RECORD)
        node.create_subscription(Float64MultiArray, "position_controller/commands", self.commands.append, RECORD)
        self.log = tmp / "ant_standin.log"
        with self.log.open("wb") as out:
            self.standin = subprocess.Popen(
                [sys.executable, "-m", "tests.robot.ant_standin"],
                cwd=REPO,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        self.graph = Graph(params_copy(tmp / "ant_robot.yaml"))

    def wait(self, condition: Callable[[], Any], what: str, timeout_s: float = TIMEOUT) -> Any:
        """wait_until, with the launcher's and the stand-in's output in the failure."""
        try:
            return wait_until(condition, timeout_s, what)
        except AssertionError as err:
            height = self.odom[-1].pose.pose.position.z if self.odom else float("nan")
            raise AssertionError(
                f"{err}\ntorso at {height:.3f} m, {len(self.commands)} commands heard\n"
                f"launcher:\n{self.graph.output()[-4000:]}\n"
                f"stand-in (exit {self.standin.poll()}):\n{self.log.read_text(errors='replace')[-2000:]}"
            ) from None

    def ticks(self, n: int) -> list[Odometry]:
        """The next ``n`` Odometry messages from now (``n`` ticks of robot time), once they are all here."""
        mark = len(self.odom)
        return self.wait(lambda: len(self.odom) >= mark + n and self.odom[mark : mark + n], f"{n} ticks")

    def enable(self, on: bool = True) -> SetBool.Response:
        """The bridge's ~/enable (what ``pacman-ctl enable`` / ``enable --off`` call)."""
        return self.call(SetBool, f"/{BRIDGE}/enable", SetBool.Request(data=on))

    def select(self, velocity: float) -> SelectTask.Response:
        """The selector's select_task with one parameter (what ``pacman-ctl task --params V`` calls)."""
        request = SelectTask.Request(descriptor=TaskDescriptor(parameters=[velocity]))
        return self.call(SelectTask, SELECT_TASK_SERVICE, request)

    def call(self, kind: Any, name: str, request: Any) -> Any:
        client = self.probe.node.create_client(kind, name)
        try:
            assert client.wait_for_service(timeout_sec=TIMEOUT), f"the service {name}"
            future = client.call_async(request)
            self.wait(future.done, f"the answer of {name}")
            return future.result()
        finally:
            self.probe.node.destroy_client(client)

    def close(self) -> None:
        """Stop the graph and the stand-in; close the probe first (harness.graph.Probe.close)."""
        self.graph.kill()
        if self.standin.poll() is None:
            self.standin.terminate()
            try:
                self.standin.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.standin.kill()
                self.standin.wait(timeout=10)


@pytest.fixture(scope="module")
def family() -> Any:
    return install_family()


@pytest.fixture(scope="module")
def ant(family: Any, probe: Probe, tmp_path_factory: pytest.TempPathFactory) -> Iterator[AntGraph]:
    started = AntGraph(probe, tmp_path_factory.mktemp("ant_graph"))
    active = re.compile(r"\[launch\] .*all \d+ managed nodes active")
    try:
        started.wait(lambda: any(active.search(line) for line in started.graph.lines), "the graph active")
        yield started
    finally:
        probe.close()  # before the graph and the stand-in stop (Probe.close)
        started.close()


@dataclass
class Run:
    """What the probe recorded from ``~/enable`` on, while the selected member commanded the Ant."""

    member: int
    observations: list[Observation]  # steps in order, consecutive, from the first after enable
    actions: list[Action]  # the selected member's, from enable on
    commands: list[np.ndarray]  # position_controller/commands, from enable on
    startup: list[np.ndarray]  # what the probe heard before enable: the start-up safe command
    measured: int  # where the JointStates recorded just before enable start (one of them is the ramp's start)
    sent: list[Action] = field(default_factory=list)  # the action each command came from
    alphas: list[float] = field(default_factory=list)  # each command's place on the enable ramp (1: the target)


def consecutive(observations: list[Observation]) -> list[Observation]:
    """The observations in step order, up to the first step the probe missed (a reliable writer of depth 20 may
    drop for a reader that fell behind)."""
    ordered = sorted({o.step: o for o in observations}.values(), key=lambda o: o.step)
    for k in range(1, len(ordered)):
        if ordered[k].step != ordered[k - 1].step + 1:
            return ordered[:k]
    return ordered


@pytest.fixture(scope="module")
def run(ant: AntGraph, probe: Probe) -> Run:
    """Set the task, enable, record WINDOW observations from the one enable started, and their commands."""
    ant.graph.wait_line(
        rf"\[{BRIDGE}\] .*start-up: the inputs are healthy, sent the safe command \(hold_position\)", 30
    )

    # Before enable: the observations carry the starting task mid-vector, and the one command, hold_position's at
    # start-up, is a pose the robot then holds, within the limits (the probe's reader matched the bridge's writer
    # before it went out, or it heard nothing). That pose is of the first JointStates the bridge read, which a
    # probe new to the graph may not have recorded on a loaded machine: the newest one shows the hold instead.
    def commanded(velocity: float) -> bool:
        """The newest observation holds ``velocity`` as its velocity command, in every frame."""
        heard = probe.observations[ant.observed :]
        return bool(heard) and frames(heard[-1])[:, OFFSET["velocity_command"]].tolist() == [velocity] * 3

    ant.wait(lambda: commanded(START_TASK), f"observations of the task {START_TASK}")
    startup = [np.array(c.data) for c in ant.commands]
    pose = np.array(ant.joints[-1].position)
    assert len(startup) <= 1 and all(np.all(np.abs(pose - c) < TOLERANCE) for c in startup), (startup, pose)
    assert all(np.array_equal(c, np.clip(c, LOWER, UPPER)) for c in startup), startup
    answer = ant.select(TASK)
    assert answer.accepted, answer.reason
    member = answer.selection.member
    ant.wait(lambda: commanded(TASK), f"observations of the task {TASK}")
    observed, acted, sent, measured = len(probe.observations), len(probe.actions), len(ant.commands), recent(ant)
    done = ant.enable()
    assert done.success and "enabled: commands on /position_controller/commands" in done.message, done.message

    def reset_at() -> tuple[int] | None:
        """Where the enable's reset is among the observations since the mark (a few before it were published
        while the service call was under way): the last one whose three frames are equal (builder.reset() fills
        the history with the first frame) before the first that holds a last action (the first command's)."""
        recorded = consecutive(probe.observations[observed:])
        acting = next((k for k, o in enumerate(recorded) if part(frames(o)[2], "actions").any()), None)
        if acting is None:
            return None
        filled = [k for k in range(acting) if (frames(recorded[k]) == frames(recorded[k])[0]).all()]
        return (filled[-1] if filled else -1,)

    (reset,) = ant.wait(reset_at, "an observation holding a command's action")
    assert reset >= 0, "no observation with its history filled at enable"
    ant.wait(lambda: len(consecutive(probe.observations[observed:])) > reset + WINDOW + 10, f"{WINDOW} observations")
    observations = consecutive(probe.observations[observed:])[reset : reset + WINDOW]
    commands = [np.array(c.data) for c in ant.commands[sent:]]
    # Every command answers an observation published before it; once the member has answered a few after the
    # newest observation heard now, its actions of every command are here (one writer's messages come in order).
    newest = probe.observations[-1].step
    ant.wait(lambda: any(a.member == member and a.step >= newest + 3 for a in probe.actions[acted:]), "actions")
    actions = [a for a in probe.actions[acted:] if a.member == member and a.episode == 0]
    return Run(member, observations, actions, commands, startup, measured)


def test_the_graph_comes_up_with_the_controllers_joints_checked(ant: AntGraph, probe: Probe) -> None:
    """The bridge read position_controller's declared joints (the stand-in's controller node, as ros2_control
    declares them): the MJCF order, the file's command.joints; the JointState names them in that order too."""
    line = ant.graph.wait_line(rf"\[{BRIDGE}\] .*controller /position_controller declares the joints", 10)
    assert "in their order" in line.string
    configured = "ticks on /joint_states at most 20 Hz; position commands on /position_controller/commands for "
    assert configured + ", ".join(MJCF_JOINTS) in ant.graph.output()
    assert COMMAND["joints"] == MJCF_JOINTS and COMMAND["policy_joints"] == HIPS_THEN_ANKLES
    ant.wait(lambda: ant.joints, "a JointState")
    assert list(ant.joints[-1].name) == MJCF_JOINTS


def tick_of(stamps: list[int], msg: Any) -> int:
    """The stand-in tick a message belongs to: the JointState stamped last before it. A tick stamps and sends its
    three messages one after another (joint_states, imu, odom), microseconds apart; ticks are 50 ms apart."""
    i = bisect.bisect_right(stamps, stamp_ns(msg)) - 1
    assert i >= 0 and stamp_ns(msg) - stamps[i] < 20_000_000, "a message 20 ms or more after its tick's JointState"
    return i


def env_frame(ant_env: Any, messages: dict[str, Any], task: float, action: np.ndarray) -> np.ndarray:
    """The training environment's own observation (its ``_observe``: its builder on the messages of its MuJoCo
    state) with the robot put in the state the three messages describe, the newest frame: the torso's orientation
    and angular velocity from the Imu, its position and its body-frame linear velocity from the Odometry (the free
    joint's qvel[0:3] is the world-frame velocity, R twist.linear), the hinges from the JointState."""
    import mujoco

    joints, imu, odom = messages["joint_states"], messages["imu"], messages["odom"]
    p, q = odom.pose.pose.position, imu.orientation
    lin, ang = odom.twist.twist.linear, imu.angular_velocity
    quat = np.array([q.w, q.x, q.y, q.z])
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, quat / np.linalg.norm(quat))
    qpos, qvel = np.zeros(ant_env.model.nq), np.zeros(ant_env.model.nv)
    qpos[0:3], qpos[3:7] = (p.x, p.y, p.z), quat
    qvel[0:3], qvel[3:6] = rotation.reshape(3, 3) @ [lin.x, lin.y, lin.z], (ang.x, ang.y, ang.z)
    assert list(joints.name) == ant_env.names
    qpos[ant_env.qadr], qvel[ant_env.dadr] = joints.position, joints.velocity
    ant_env.set_state(qpos, qvel)  # mj_forward
    mujoco.mj_rnePostConstraint(ant_env.model, ant_env.data)
    ant_env.command = np.array([task])
    ant_env.builder.reset()
    return ant_env._observe(action)[-FRAME:]


def find(table: dict[tuple[float, ...], Any], values: np.ndarray, what: str) -> Any:
    found = table.get(tuple(values.tolist()))
    assert found is not None, f"{what} {values.tolist()}: no recorded message has these values"
    return found


def test_the_bridges_observations_are_the_training_environments(ant: AntGraph, run: Run, family: Any) -> None:
    """Every observation from enable on, rebuilt from the recorded messages by the plugin's observation code.

    Which messages: the bridge reads each topic's newest message when it ticks. It ticks on joint_states, which the
    stand-in sends last in its tick, after imu and odom (AntStandin.tick), each to its own reader: that the bridge's
    executor thread has taken the tick's Imu and Odometry before the JointState sets the frame off is likely, not
    certain. So a frame holds the JointState of tick N beside the Imu and the Odometry of tick N or of N - 1 (when
    the stand-in sent joint_states first: of 60 frames 34 to 46 all of N; since it sends it last, 60 of 60 in two
    runs).
    Which message each frame read is found by the values it copies unchanged (joint_vel: the JointState's
    velocities; base_ang_vel: the Imu's angular velocity; base_lin_vel: the Odometry's linear twist; exact); its
    tick by the stamps. Then the whole observation (joint positions less the
    default pose, projected gravity from the quaternion, the task, the last action, the 3-frame history) is
    rebuilt from those messages, the task and the recorded last action, and compared to 1e-9. The last action is
    the recorded Action whose values the frame holds; it must be one whose command the bridge sent.

    The training environment's observation of one state of the robot is comparable with the bridge's only for the
    frames whose three messages come from one tick: there the environment, put in that tick's state, gives the
    frame, and that is the state the robot was in. For the other frames the environment, put in the state the
    three messages describe (the torso partly one tick, 50 ms, older than the joints), gives the frame too: the
    bridge computes what the environment computes from the same inputs; only the inputs' timing differs from
    training, where every frame is one state."""
    from pacman_ant_velocity.env import robot_config

    from pacman_ros.robot.terms import ObservationBuilder
    from pacman_ros.sim.env import make_env

    obs = run.observations
    stamps = [stamp_ns(js) for js in ant.joints]
    policy_order = [MJCF_JOINTS.index(j) for j in HIPS_THEN_ANKLES]
    by_velocity = {tuple(np.array(m.velocity)[policy_order].tolist()): m for m in ant.joints}
    by_rate = {(m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z): m for m in ant.imu}
    by_twist = {(m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.linear.z): m for m in ant.odom}
    by_action = {tuple(a.action): a for a in run.actions}
    sent = {tuple(a.action) for a in sent_actions(run, ant)}

    # The layout: 34 values a frame (the plugin's parse of the shipped file agrees), the velocity command 10th.
    terms = robot_config(family).observation
    assert [(s.name, s.size) for s in terms.slices] == list(SLICES.items()) and OFFSET["velocity_command"] == 9
    assert (terms.history, terms.order, terms.size) == (3, "oldest_first", 3 * FRAME)
    # The history: filled with the first frame at enable (builder.reset(); the last action zero), then oldest first.
    first = frames(obs[0])
    assert np.array_equal(first[0], first[1]) and np.array_equal(first[1], first[2]), "the history filled at enable"
    assert not part(first[2], "actions").any(), "the last action zero at enable"
    for k in range(1, len(obs)):
        now, before = frames(obs[k]), frames(obs[k - 1])
        np.testing.assert_array_equal(now[0:2], before[1:3])  # each frame moves one place towards the oldest
        assert now[:, 9].tolist() == [TASK] * 3, "the velocity command mid-vector, in every frame"

    builder = ObservationBuilder(terms)  # what PositionAnt (the environment) builds its observations with
    env = make_env(family, family.resolve(params=[TASK]), seed=0)
    kinds = {"one tick": 0, "the torso one tick older": 0, "the odometry one tick older": 0, "other": 0}
    answered_step = -1
    try:
        env.reset()
        for k, o in enumerate(obs):
            newest = frames(o)[2]
            messages = {
                "joint_states": find(by_velocity, part(newest, "joint_vel"), f"observation {k}: joint_vel"),
                "imu": find(by_rate, part(newest, "base_ang_vel"), f"observation {k}: base_ang_vel"),
                "odom": find(by_twist, part(newest, "base_lin_vel"), f"observation {k}: base_lin_vel"),
            }
            last = part(newest, "actions")
            action = np.zeros(8)
            if last.any():
                assert tuple(last.tolist()) in sent, f"observation {k}: a last action that no command came from"
                answered = find(by_action, last, f"observation {k}: the last action")
                assert answered.step < o.step, f"observation {k}: the last action answers a later observation"
                assert answered.step >= answered_step, f"observation {k}: an older last action than the one before"
                action, answered_step = np.array(answered.action), answered.step
            builder.record_action(action)
            rebuilt = builder.build(messages, task=[TASK])
            np.testing.assert_allclose(rebuilt, o.observation, rtol=0, atol=ATOL, err_msg=f"observation {k}")
            ours = env_frame(env.mujoco_env, messages, TASK, action)
            np.testing.assert_allclose(ours, newest, rtol=0, atol=ATOL, err_msg=f"observation {k}, the env's")
            j, i, t = (tick_of(stamps, m) for m in messages.values())
            lag = (j - i, j - t)
            kind = {(0, 0): "one tick", (1, 1): "the torso one tick older", (0, 1): "the odometry one tick older"}
            kinds[kind.get(lag, "other")] += 1
            if lag == (0, 0):  # one tick: the Imu's and the Odometry's orientation are the one quaternion
                q, r = messages["imu"].orientation, messages["odom"].pose.pose.orientation
                assert (q.x, q.y, q.z, q.w) == (r.x, r.y, r.z, r.w)
    finally:
        env.close()
    print(f"{len(obs)} observations rebuilt to {ATOL:g}, and by the environment; their newest frames: {kinds}")
    # At least one frame is a state the robot was in, so that the environment's comparison above is one of states.
    assert kinds["one tick"] > 0, kinds


def on_ramp(command: np.ndarray, start: np.ndarray, goal: np.ndarray) -> float | None:
    """Where ``command`` lies on the line from ``start`` to ``goal`` (alpha: 0 at start, 1 at goal), if it lies on
    it, between the two, to 1e-9; else None."""
    direction = goal - start
    if not direction.any():
        return None
    alpha = float(direction @ (command - start) / (direction @ direction))
    on = np.allclose(start + alpha * direction, command, rtol=0, atol=1e-9)
    return alpha if on and -1e-9 <= alpha <= 1 + 1e-9 else None


def sent_actions(run: Run, ant: AntGraph) -> list[Action]:
    """The action each command after enable came from (computed once), and the command's place on the enable ramp:
    the selected member's recorded Action whose target, by the mapping written out in this module, is the command
    (alpha 1), or, while the ramp lasts, whose target the command lies short of on the line from the ramp's start,
    the positions of one JointState recorded just before enable, clipped to the limits."""
    if run.sent:
        return run.sent
    starts = [np.clip(js.position, LOWER, UPPER) for js in ant.joints[run.measured :]]
    start: np.ndarray | None = None
    for n, command in enumerate(run.commands):
        found = [a for a in run.actions if np.allclose(target(a.action), command, rtol=0, atol=1e-12)]
        if found:
            run.sent.append(found[0])
            run.alphas.append(1.0)
            continue
        assert 1.0 not in run.alphas, f"command {n} {command.tolist()} is no action's target"
        candidates = [start] if start is not None else starts
        ramped = [
            (alpha, a, s)
            for a in run.actions
            for s in candidates
            if (alpha := on_ramp(command, s, target(a.action))) is not None
        ]
        assert ramped, f"command {n} {command.tolist()}: no action's target, nor on the ramp to one"
        alpha, action, start = ramped[0]
        run.sent.append(action)
        run.alphas.append(alpha)
    return run.sent


def test_each_joint_gets_its_own_target_in_the_controllers_order(ant: AntGraph, run: Run) -> None:
    """Every command since enable, once the ramp is over, is default_pose + 0.5 * action, the action (hips, then
    ankles) put in the MJCF order by name, clipped to the joint ranges; one action each, in step order; a mix-up of
    the orders would show."""
    sent = sent_actions(run, ant)
    steps = [a.step for a in sent]
    assert steps == sorted(set(steps)), "each command a newer action than the last"
    identity = np.arange(8)
    for command, action, alpha in zip(run.commands, sent, run.alphas):
        assert np.all(command >= LOWER) and np.all(command <= UPPER)
        if alpha < 1:
            continue  # on the ramp: test_the_enable_ramps_from_the_measured_pose_to_the_policys_targets
        # The same action unpermuted (the policy's order taken for the controller's) gives another command.
        assert not np.allclose(target(action.action, identity), command, rtol=0, atol=1e-6), command
    # Joint by joint, by name: hip_2 is the action's second value and the command's third, ankle_1 the fifth and
    # the second.
    command, action = run.commands[-1], np.array(sent[-1].action)
    for joint in MJCF_JOINTS:
        c, p = MJCF_JOINTS.index(joint), HIPS_THEN_ANKLES.index(joint)
        expected = min(max(DEFAULT[c] + SCALE * action[p], LOWER[c]), UPPER[c])
        assert command[c] == pytest.approx(expected, abs=1e-12), joint
    clipped = sum(int(np.any(np.abs(DEFAULT + SCALE * np.array(a.action)[POLICY_INDEX] - c) > 1e-12))
                  for a, c, alpha in zip(sent, run.commands, run.alphas) if alpha == 1)  # fmt: skip
    print(f"{run.alphas.count(1.0)} commands after the ramp, each its action's target; {clipped} with a joint clipped")


def test_the_enable_ramps_from_the_measured_pose_to_the_policys_targets(ant: AntGraph, run: Run) -> None:
    """command.ramp_s: the first commands after enable lie on the line from the pose measured at enable (one
    JointState recorded just before it) to their action's target, alpha rising from near 0 to 1 over the ramp, and
    from then on each command is its action's target (alpha 1). How many ticks the ramp spans is the machine's
    timing (about RAMP_S / 0.05 s); only its shape is asserted."""
    sent_actions(run, ant)
    ramped = [alpha for alpha in run.alphas if alpha < 1]
    assert len(ramped) >= 3, f"{len(ramped)} commands on a {RAMP_S} s ramp: {run.alphas}"
    assert run.alphas[: len(ramped)] == ramped, f"a target before the ramp ended: {run.alphas}"
    assert ramped[0] < 0.5, f"the first command already {ramped[0]:.2f} of the way to its target"
    assert all(b > a for a, b in zip(ramped, ramped[1:])), f"the ramp goes back: {ramped}"
    assert len(run.alphas) > len(ramped) + 10, "the targets themselves after the ramp"
    print(f"{len(ramped)} commands on the ramp, alpha {', '.join(f'{a:.2f}' for a in ramped)}")


def held_pose(ant: AntGraph, command: np.ndarray, after: int = 0) -> bool:
    """Whether a command is the hold of a measured pose: the positions of a JointState recorded from index
    ``after`` on, clipped to the limits."""
    return any(np.array_equal(command, np.clip(js.position, LOWER, UPPER)) for js in ant.joints[after:])


def recent(ant: AntGraph) -> int:
    """An index into the recorded JointStates a little before the bridge's newest (each may hear a tick first)."""
    return max(len(ant.joints) - 10, 0)


def test_hold_position_keeps_the_ant_standing_when_disabled(ant: AntGraph, run: Run) -> None:
    """Disabled, the bridge sends the safe command once: hold_position, the pose measured then. The stand-in holds
    it, and over 3 s of robot time the torso stays above FALLEN and settles (with zero effort the Ant sinks below
    FALLEN: tests/robot/test_ant_standin.py, test_zero_effort_lets_the_ant_sink_onto_its_joint_stops)."""
    measured = recent(ant)
    done = ant.enable(False)
    assert done.success and done.message == "disabled: the safe command was sent", done.message
    # The probe may hear the answer before the command (another topic); the command comes after the policy's last.
    ant.wait(lambda: held_pose(ant, np.array(ant.commands[-1].data), measured), "the pose measured at disable")
    held, sent = np.array(ant.commands[-1].data), len(ant.commands)
    heights = [o.pose.pose.position.z for o in ant.ticks(HOLD_TICKS)]
    assert min(heights) > FALLEN, f"the torso sank to {min(heights):.3f} m on hold_position"
    settled = heights[-int(1.0 / TICK_S) :]
    assert max(settled) - min(settled) < 0.01, f"the torso still moving in the last second: {settled}"
    assert len(ant.commands) == sent, "a command after the safe one while disabled"
    pose = np.array(ant.joints[-1].position)
    assert np.all(np.abs(pose - held) < TOLERANCE), (pose.tolist(), held.tolist())
    print(f"held {held.round(3).tolist()}: the torso between {min(heights):.3f} and {max(heights):.3f} m")


def test_the_estop_sends_the_hold_and_refuses_enable_until_released(ant: AntGraph, run: Run, probe: Probe) -> None:
    """Enabled again, the policy commanding: true on the latched e-stop sends the hold (the pose measured then) and
    disables; ~/enable is refused while it holds and nothing reaches the robot though the member still acts; false
    does not enable by itself, and ~/enable commands again."""
    estop = probe.node.create_publisher(Bool, "estop", LATCHED)
    try:
        sent = len(ant.commands)
        assert ant.enable().success
        ant.wait(lambda: len(ant.commands) > sent + 5, "commands once enabled again")
        assert not held_pose(ant, np.array(ant.commands[-1].data)), "a policy's command"
        ant.wait(lambda: estop.get_subscription_count() > 0, "the bridge subscribed to the e-stop")
        lines, sent, measured = len(ant.graph.lines), len(ant.commands), recent(ant)
        estop.publish(Bool(data=True))
        ant.graph.wait_line(rf"\[{BRIDGE}\] .*e-stop on /estop: the safe command sent, disabled", 20, after=lines)

        def safe_last() -> bool:
            return len(ant.commands) > sent and held_pose(ant, np.array(ant.commands[-1].data), measured)

        ant.wait(safe_last, "the hold of the pose measured at the e-stop")
        stopped, acted = len(ant.commands), len(probe.actions)
        refused = ant.enable()
        assert not refused.success and "the e-stop on /estop holds (true)" in refused.message, refused.message
        ant.ticks(10)  # half a second of robot time: the member still acts, nothing reaches the robot
        assert any(a.member == run.member for a in probe.actions[acted:]), "the member's actions"
        assert len(ant.commands) == stopped, "a command while the e-stop holds"
        estop.publish(Bool(data=False))
        ant.graph.wait_line(rf"\[{BRIDGE}\] .*e-stop on /estop released", 20, after=lines)
        assert len(ant.commands) == stopped, "the release enabled by itself"
        assert ant.enable().success
        ant.wait(lambda: len(ant.commands) > stopped + 5, "commands once enabled after the release")
        assert not held_pose(ant, np.array(ant.commands[-1].data)), "a policy's command"
        assert ant.enable(False).success
    finally:
        estop.publish(Bool(data=False))  # latched: no later bridge of this session may start e-stopped
        probe.node.destroy_publisher(estop)


def test_a_killed_bridge_is_restarted_and_holds_the_ant_where_it_stands(ant: AntGraph, run: Run) -> None:
    """SIGKILL sends nothing: the controller keeps the dead bridge's last policy target. The launcher restarts the
    bridge, which, its inputs healthy, sends its safe command once, hold_position: the pose measured then, so the
    Ant is held where it stands rather than driven to a constant; it starts disabled, as at first."""
    sent = len(ant.commands)
    assert ant.enable().success
    ant.wait(lambda: len(ant.commands) > sent + 5, "commands once enabled")
    assert not held_pose(ant, np.array(ant.commands[-1].data)), "a policy's command"
    lines, measured = len(ant.graph.lines), len(ant.joints)  # the restarted bridge measures a pose after the kill
    killed_at = len(ant.commands)
    os.kill(ant.graph.pids()[BRIDGE], signal.SIGKILL)
    ant.graph.wait_line(rf"\[launch\] started {BRIDGE}", 30, after=lines)
    ant.graph.wait_line(
        rf"\[{BRIDGE}\] .*start-up: the inputs are healthy, sent the safe command \(hold_position\)", 60, after=lines
    )
    heights = [o.pose.pose.position.z for o in ant.ticks(HOLD_TICKS)]  # disabled: nothing but the hold goes out
    # The hold goes out once, as soon as the controller has subscribed: the probe's reader of the restarted bridge's
    # new writer may not have matched by then, so it may not hear it. What it hears is only that hold.
    after = [np.array(c.data) for c in ant.commands[killed_at:]]
    assert len(after) <= 1 and all(held_pose(ant, c, measured) for c in after), after
    # Held where it stands: the joints steady at the pose they had (zero effort would let them sink onto their
    # stops) and the torso steady at whatever height the dead bridge's last target left it, above FALLEN.
    pose = np.array(ant.joints[-HOLD_TICKS].position)
    assert np.all(np.abs(np.array(ant.joints[-1].position) - pose) < TOLERANCE), (ant.joints[-1].position, pose)
    assert min(heights) > FALLEN and max(heights) - min(heights) < 0.02, (min(heights), max(heights))


def test_a_bridge_off_the_committees_control_period_is_refused_at_configure(family: Any, tmp_path: Path) -> None:
    """The Ant committee's members were trained at 0.05 s: a bridge started by hand at 25 Hz refuses to configure
    in one line naming both numbers, and exits 2."""
    doc = yaml.safe_load(PARAMS.read_text())
    name = f"{BRIDGE}_rate"
    section = {**doc[BRIDGE]["ros__parameters"], "rate_hz": 25.0, "autostart": True}
    params = tmp_path / "rate.yaml"
    params.write_text(
        yaml.safe_dump({"/**": {"ros__parameters": {"committee": str(COMMITTEE)}}, name: {"ros__parameters": section}})
    )
    done = subprocess.run(
        [sys.executable, "-m", "sim_bridge.robot_bridge", "--ros-args", "-r", f"__node:={name}", "--params-file",
         str(params)],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    refusals = [line for line in done.stderr.splitlines() if "configure failed" in line]
    expected = r"parameter 'rate_hz': rate_hz 25 is 25% off the committee's control period 0.05 s \(20 Hz\)"
    assert len(refusals) == 1 and re.search(expected, refusals[0]), done.stderr
