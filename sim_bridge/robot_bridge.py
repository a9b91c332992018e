"""pacman-robot-bridge: the sim's place in the graph taken by a robot that speaks standard ROS messages.

At ``rate_hz`` (its own timer, or the arrivals of the ``tick_on`` topic decimated to that rate) it assembles the
committee's observation from the layout's topics (sensor_msgs/JointState, sensor_msgs/Imu, nav_msgs/Odometry,
geometry_msgs/Twist) and the terms around them (the last action sent, projected gravity, the task parameters,
histories: ``pacman_ros.robot.terms.ObservationBuilder``) and publishes it on /sim/observation, as the sim does, so
the selector and the policies run unchanged. The selected member's newest action becomes one command per joint
(``pacman_ros.robot.command``: direct, or position targets from the default pose within the joint limits and
``max_step``, put in the controller's joint order) on the controller's topic: std_msgs/Float64MultiArray on
``<controller>/commands`` (forward_command_controller) or trajectory_msgs/JointTrajectory on
``<controller>/joint_trajectory`` (joint_trajectory_controller). The whole section is read at once by
``pacman_ros.robot.config.parse_robot``.

Safety: it starts disabled, and no policy command reaches the robot until ``~/enable`` (std_srvs/SetBool) is
called with true (refused while the latched ``estop`` topic holds true); false sends the safe command once and
stops. The safe command (``pacman_ros.robot.safe``) is a constant, the joint positions measured when it took over
(``hold_position``) or ``damping``; ``ramp_s`` blends from the measured pose to the policy's targets on enable.
While an input (a topic, or the actions) is stale or not a number, each tick sends the safe command (``on_stale:
stop``) or the last command (``hold``), and /diagnostics says which input and why (``pacman_ros.robot.watchdog``).
Once per activation, as soon as its inputs are healthy, it sends the safe command (a controller left holding a
dead bridge's last command is brought to safe); on an e-stop and on shutdown (SIGINT, SIGTERM, deactivate) too.

A managed (lifecycle) node, like the policies: ``configure`` reads and checks the section against the committee's
observation, action and task sizes and its control period (``rate_hz`` within 1 %, unless
``allow_rate_mismatch``), waits up to ``input_timeout`` for a message of every topic, reads the controller's
declared ``joints`` when its node answers (``controller_check``), and refuses in one line (logged, on
/diagnostics; the node stays unconfigured and nothing is sent) a key it cannot use, a topic that carries another
type, a joint its JointState lacks, a controller that declares other joints; ``activate`` starts the observations.
A message that cannot be read while running only makes its input unhealthy.

Its /diagnostics status carries the input-to-command latency (``pacman_ros.robot.latency``): p50, p99 and max over
the last minute of commands, from the arrival that made a tick to the command answering that tick's observation.
The control path takes the inputs and the actions, and sends the observation and a Float64MultiArray command, as
CDR bytes (``pacman_ros.nodes.cdr``), not as rclpy message objects.
"""

from __future__ import annotations

import re
import signal
import threading
import time
from typing import Any

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterType, SetParametersResult
from rclpy.duration import Duration as RclDuration
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import LifecycleState, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.publisher import Publisher
from rclpy.qos import qos_profile_sensor_data
from rclpy.signals import uninstall_signal_handlers
from rclpy.subscription import Subscription
from rclpy.wait_for_message import wait_for_message
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Bool, Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from pacman_msgs.msg import Action, CommitteeSelection, Observation
from pacman_ros.committee.control_period import control_period, rate_problem
from pacman_ros.nodes import cdr
from pacman_ros.nodes.committee_loader import declare_committee
from pacman_ros.nodes.diagnostics import OK, WARN, Diagnostics
from pacman_ros.nodes.graph_parts import ROLE_KEY, WORLD
from pacman_ros.nodes.hot_path import HotLoop
from pacman_ros.nodes.lifecycle_guard import ACTIVE, INACTIVE, UNCONFIGURED, ManagedNode
from pacman_ros.nodes.names import BRIDGE
from pacman_ros.nodes.parameters import accept, declare, refuse
from pacman_ros.nodes.qos import (
    ACTION_TOPIC,
    EVENTS,
    LATCHED,
    NEWEST,
    OBSERVATION_TOPIC,
    SELECTION_TOPIC,
    SIM_TASK_TOPIC,
    create_graph_publisher,
)
from pacman_ros.nodes.runner import ConfigurationError, run_node
from pacman_ros.nodes.section_parameters import declare_any, parameter_tree
from pacman_ros.nodes.sim_status import sim_task_message
from pacman_ros.nodes.wire import from_wire, to_wire, wall_stamp
from pacman_ros.robot.command import JOINT_TRAJECTORY, POSITION, CommandMapping, check_controller_joints
from pacman_ros.robot.config import COMMAND_SECTION_KEYS, RobotConfig, parse_robot
from pacman_ros.robot.latency import CommandLatency
from pacman_ros.robot.layout import (
    IMU,
    JOINT_STATE,
    MESSAGE_TYPES,
    ODOMETRY,
    TWIST,
    LayoutError,
    MissingValueError,
    SampleError,
)
from pacman_ros.robot.pose import DEFAULT_POSE
from pacman_ros.robot.safe import Ramp, SafeCommand, read_joints, reading_topic
from pacman_ros.robot.terms import OBSERVATION_KEYS, TERM_KEYS, ObservationBuilder, ObservationTerms, TermInputError
from pacman_ros.robot.watchdog import HOLD, ON_STALE, STOP, InputChange, InputWatchdog
from pacman_ros.tasks.family import Task

ACTIONS = ACTION_TOPIC  # the watchdog's name for the committee's actions, beside the layout's topics
MESSAGE_CLASSES: dict[str, Any] = {JOINT_STATE: JointState, IMU: Imu, ODOMETRY: Odometry, TWIST: Twist}
ESTOP_TYPE = "std_msgs/msg/Bool"
AUTO, REQUIRED, OFF = "auto", "required", "off"
CONTROLLER_CHECKS = (AUTO, REQUIRED, OFF)
CONTROLLER_GRACE_S = 2.0  # auto: how long configure looks for the controller's node in the graph
ESTOP_WAIT_S = 1.0  # configure: how long it waits for the latched e-stop state of a topic that has a publisher
TICK_ON_SLACK = 0.25  # tick_on: an arrival up to this part of a period before the tick is due ticks
MAX_CATCH_UP_S = 0.1  # late ticks within this are made up at once; a longer stall is skipped (as the sim does)
STATUS_PERIOD_S = 1.0
LOG_THROTTLE_S = 5.0
GRAPH_POLL_S = 0.05
ACK_WAIT_S = 1.0  # how long the safe command at shutdown waits for the controller to acknowledge it
_SLICE_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


class RobotBridgeNode(ManagedNode):
    """Observation from the robot's topics to /sim/observation; the selected member's action to the controller."""

    def __init__(self) -> None:
        super().__init__(BRIDGE)
        _, self.manifest, self.family = declare_committee(self)
        self.rate_hz = declare(
            self,
            "rate_hz",
            20.0,
            "Control rate: observations per second (the selected member's answer to each is one command). "
            "configure refuses one more than 1 % off the committee's control period (allow_rate_mismatch).",
            read_only=True,
            float_range=(0.1, 10_000.0),
        )
        self.allow_rate_mismatch = declare(
            self,
            "allow_rate_mismatch",
            False,
            "Accept a rate_hz more than 1 % off 1 / the committee's control period (its members then act at "
            "another period than they were trained at).",
            read_only=True,
        )
        self.tick_on = declare(
            self,
            "tick_on",
            "",
            "A topic of the observation (e.g. joint_states) whose arrivals make the ticks, decimated to rate_hz; "
            "empty: the bridge's own timer. While it is silent the ticks go on at rate_hz (the watchdog's).",
            read_only=True,
        )
        self.stale_periods = declare(
            self,
            "stale_periods",
            2.0,
            "An input (a topic of the layout, or the committee's actions) whose newest message is older than this "
            "many control periods is stale: the command stops or holds (on_stale) and /diagnostics says so.",
            float_range=(1.0, 1_000_000.0),
        )
        self.on_stale = declare(
            self,
            "on_stale",
            STOP,
            "While an input is stale or not a number: 'stop' sends the safe command (command.safe) each tick, "
            "'hold' the last command sent.",
        )
        self.input_timeout = declare(
            self,
            "input_timeout",
            10.0,
            "configure: seconds to wait for a first message on every topic of the layout (and, with "
            "controller_check: required, for the controller's node).",
            float_range=(0.0, 3600.0),
        )
        self.estop_topic = declare(
            self,
            "estop_topic",
            "estop",
            "The e-stop (std_msgs/Bool, latched: reliable, transient local): true sends the safe command at once "
            "and disables, and enable is refused while it holds. Empty: no e-stop.",
            read_only=True,
        )
        self.controller_check = declare(
            self,
            "controller_check",
            AUTO,
            "configure reads the controller's declared 'joints' parameter and refuses a command.joints that differs: "
            f"'{AUTO}' when its node (named like command.controller) is in the graph within "
            f"{CONTROLLER_GRACE_S:g} s and answers within input_timeout, '{REQUIRED}' refuses to configure "
            f"without that answer, '{OFF}' never asks.",
            read_only=True,
        )
        autostart = self.declare_autostart()
        if self.on_stale not in ON_STALE:
            raise ConfigurationError(
                f"parameter 'on_stale' is {self.on_stale!r}: expected one of {', '.join(ON_STALE)}"
            )
        if self.controller_check not in CONTROLLER_CHECKS:
            raise ConfigurationError(
                f"parameter 'controller_check' is {self.controller_check!r}: expected one of "
                f"{', '.join(CONTROLLER_CHECKS)}"
            )
        self.add_on_set_parameters_callback(self.on_set_parameters)
        self.add_post_set_parameters_callback(self.on_parameters_set)

        self.lock = threading.Lock()  # between the executor thread (services, lifecycle, e-stop) and the main thread
        self.stopping = False  # SIGINT / SIGTERM: send the safe command, then exit
        self.robot: RobotConfig | None = None
        self.builder: ObservationBuilder | None = None
        self.watchdog: InputWatchdog | None = None
        self.inputs: dict[Subscription, str] = {}  # the layout's subscriptions (on the control path) and topics
        self.estop_sub: Subscription | None = None
        self.command_pub: Publisher | None = None
        self.tick_topic = ""  # the layout's topic named by tick_on ("" for the timer)
        self.arrived = False  # tick_on: a message of tick_topic came since the last look
        self.arrived_at = 0.0  # tick_on: when the newest one came (the tick it makes begins then)
        self.latency = CommandLatency()
        self.values: dict[str, np.ndarray] = {}  # each slice's latest values
        self.position_topic = ""  # the JointState topic whose positions of the controller's joints the layout reads
        self.measured: np.ndarray | None = None  # the newest readable positions of the controller's joints
        self.velocities: np.ndarray | None = None  # the newest velocities damping reads (None: unreadable)
        self.enabled = False
        self.estopped = False
        self.startup_pending = False  # activated: the safe command goes out once the inputs are healthy
        self.sent_any = False
        self.sent_since_enable = False
        self.last_sent: np.ndarray | None = None
        self.safe_command: SafeCommand | None = None  # the safe behaviour since it last took over
        self.ramp: Ramp | None = None
        self.last_warning = 0.0
        # The member the selection names (main thread), and the last action taken.
        self.gate: int | None = None
        self.task: Task | None = None
        self.action_step, self.held = -1, -1  # the step and member of the last action taken
        self.step = -1  # the step of the observation sent last (one episode, 0, for as long as the node runs)
        self.counts = dict(
            observations=0,
            commands=0,
            safe_commands=0,
            held_commands=0,
            ignored_actions=0,
            skipped_ticks=0,
            waiting_for_task=0,
        )

        self.hot = HotLoop(self)
        self.diagnostics = Diagnostics(self)
        self.obs_pub = create_graph_publisher(self, Observation, OBSERVATION_TOPIC)
        # The task it follows, latched, as the sim does: a restarted selector resumes it.
        self.task_pub = create_graph_publisher(self, CommitteeSelection, SIM_TASK_TOPIC)
        self.task_pub.publish(sim_task_message(Task("", np.zeros(self.family.param_dim)), None, 0))
        self.selection_sub = self.hot.subscribe(CommitteeSelection, SELECTION_TOPIC)  # selections come first
        # The control stream's messages in and out as CDR bytes (nodes/cdr.py): building rclpy's message objects
        # was about 30 % of the control loop's CPU per tick.
        self.action_sub = self.hot.subscribe(Action, ACTION_TOPIC, NEWEST, raw=True)
        self.create_service(SetBool, "~/enable", self.on_enable)
        self.create_timer(STATUS_PERIOD_S, self.report_status)
        # rclpy's own handlers would shut the context down before the safe command could go out.
        uninstall_signal_handlers()
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self.on_signal)
        self.start(autostart)

    def on_signal(self, signum: int, frame: Any) -> None:
        self.stopping = True
        self.hot.wake()

    # -- parameters (executor thread) ----------------------------------------------------------
    def on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """Validate only; on_parameters_set commits."""
        for p in parameters:
            if p.name == "on_stale" and p.value not in ON_STALE:
                return refuse(f"on_stale is {p.value!r}: expected one of {', '.join(ON_STALE)}")
        return accept()

    def on_parameters_set(self, parameters: list[Parameter]) -> None:
        for p in parameters:
            if p.name in ("stale_periods", "on_stale", "input_timeout"):
                setattr(self, p.name, p.value)

    def read_robot(self) -> RobotConfig:
        """The observation, the command and the safe behaviour from the parameters (LayoutError naming the key)."""
        names = declare_any(self, "observation.slices", "The observation's slices, in order.")
        if not isinstance(names, list) or not all(isinstance(n, str) and _SLICE_NAME.match(n) for n in names):
            raise LayoutError(f"observation.slices: expected a list of slice names (letters, digits, _); got {names!r}")
        slice_keys = [f"{name}.{key}" for name in names for key in TERM_KEYS]
        observation = parameter_tree(self, "observation", [*OBSERVATION_KEYS, *slice_keys], "The observation")
        observation["slices"] = names
        command = parameter_tree(self, "command", COMMAND_SECTION_KEYS, "The command mapping")
        pose = parameter_tree(self, DEFAULT_POSE, (), "The default pose") or declare_any(
            self, DEFAULT_POSE, "The default pose: a mapping joint -> position, or a list in command.joints' order."
        )
        section = {"observation": observation, "command": command, DEFAULT_POSE: pose}
        family = self.family
        return parse_robot(
            section,
            obs_dim=family.obs_dim,
            action_dim=family.action_dim,
            param_dim=family.param_dim,
            whose=f"the committee's ({family.name})",
        )

    # -- lifecycle (executor thread) -------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            robot = self.read_robot()
            self.check_rate()
            tick_topic = self.check_tick_on(robot.observation)
            deadline = time.monotonic() + self.input_timeout
            self.check_topics(robot.observation, deadline)
            self.check_estop_topic()  # after the inputs came: the graph has shown this process their publishers
            self.check_controller(robot.command, deadline)
            estopped = self.initial_estop()
        except LayoutError as err:
            return self.configure_failed(str(err))
        mapping = robot.command
        with self.lock:
            self.robot, self.builder, self.tick_topic = robot, ObservationBuilder(robot.observation), tick_topic
            self.watchdog = InputWatchdog([*robot.observation.topics, ACTIONS])
            self.values, self.measured, self.velocities = {}, None, None
            self.position_topic = reading_topic(robot.observation.slices, mapping.joints, "position")
            # On the control path: the main thread reads them between ticks, no executor wake-up per message.
            self.inputs = {
                self.hot.subscribe(MESSAGE_CLASSES[kind], topic, qos_profile_sensor_data, raw=True): topic
                for topic, kind in robot.observation.topics.items()
            }
            msg_type = JointTrajectory if mapping.kind == JOINT_TRAJECTORY else Float64MultiArray
            self.command_pub = self.create_publisher(msg_type, mapping.topic, EVENTS)
            self.estopped = estopped
            if self.estop_topic:
                self.estop_sub = self.create_subscription(Bool, self.estop_topic, self.on_estop, LATCHED)
            self.configured()
        ticks = f"on {self.resolve_topic_name(tick_topic)} at most" if tick_topic else "at"
        estop = (
            self.resolve_topic_name(self.estop_topic) + (" (holds)" if estopped else "") if self.estop_topic else "none"
        )
        topics = ", ".join(robot.observation.topics) or "no topic"
        self.get_logger().info(
            f"configured: observation of {robot.observation.size} from {topics} "
            f"({robot.observation.sizes()}), ticks {ticks} {self.rate_hz:g} Hz; {mapping.mode} commands on "
            f"{self.resolve_topic_name(mapping.topic)} for {', '.join(mapping.joints)}; safe {robot.safe.kind}; "
            f"e-stop {estop}; disabled until ~/enable"
        )
        return TransitionCallbackReturn.SUCCESS

    def check_rate(self) -> None:
        """rate_hz within 1 % of the committee's control period (or allow_rate_mismatch)."""
        problem = rate_problem(self.rate_hz, control_period(self.manifest))
        if problem and not self.allow_rate_mismatch:
            raise LayoutError(f"parameter 'rate_hz': {problem}")

    def check_tick_on(self, terms: ObservationTerms) -> str:
        """The layout's topic that tick_on names ("" without tick_on)."""
        if not self.tick_on:
            return ""
        wanted = self.resolve_topic_name(self.tick_on)
        topic = next((t for t in terms.topics if self.resolve_topic_name(t) == wanted), "")
        if not topic:
            raise LayoutError(
                f"parameter 'tick_on': {wanted} is not a topic of the observation (it reads "
                f"{', '.join(self.resolve_topic_name(t) for t in terms.topics) or 'none'})"
            )
        return topic

    def topic_types(self, name: str) -> list[str]:
        return dict(self.get_topic_names_and_types()).get(name, [])

    def check_estop_topic(self) -> None:
        """An e-stop topic that is in the graph carries std_msgs/Bool (a topic of the layout, as the graph shows it
        once its first message came; another one as far as the graph shows it by then)."""
        if not self.estop_topic:
            return
        name = self.resolve_topic_name(self.estop_topic)
        types = self.topic_types(name)
        if types and ESTOP_TYPE not in types:
            raise LayoutError(f"parameter 'estop_topic': topic {name} carries {', '.join(types)}, not {ESTOP_TYPE}")

    def initial_estop(self) -> bool:
        """The latched e-stop state, where the topic has a publisher (true holds the e-stop from the start)."""
        if not self.estop_topic or not self.count_publishers(self.estop_topic):
            return False
        received, msg = wait_for_message(Bool, self, self.estop_topic, qos_profile=LATCHED, time_to_wait=ESTOP_WAIT_S)
        return bool(received and msg.data)

    def check_topics(self, terms: ObservationTerms, deadline: float) -> None:
        """Every topic carries its slice's type and says something by ``deadline``; JointStates name every joint
        the layout reads."""
        for topic, kind in terms.topics.items():
            name, wanted = self.resolve_topic_name(topic), MESSAGE_TYPES[kind]
            while True:
                types = self.topic_types(name)
                if types and wanted not in types:
                    raise LayoutError(
                        f"topic {name} carries {', '.join(types)}, but the layout reads it as {kind} ({wanted})"
                    )
                if types or time.monotonic() >= deadline:
                    break
                time.sleep(GRAPH_POLL_S)
            received, msg = wait_for_message(
                MESSAGE_CLASSES[kind],
                self,
                topic,
                qos_profile=qos_profile_sensor_data,
                time_to_wait=max(deadline - time.monotonic(), 0.01),
            )
            if not received:
                raise LayoutError(f"topic {name}: no {wanted} message within input_timeout {self.input_timeout:g} s")
            try:
                terms.read(topic, msg)
            except MissingValueError as err:  # a NaN may pass; a missing joint will not come
                raise LayoutError(str(err)) from None
            except SampleError:
                pass

    def check_controller(self, mapping: CommandMapping, deadline: float) -> None:
        """command.joints against the joints the controller's node declares (controller_check)."""
        if self.controller_check == OFF:
            return
        node = self.resolve_topic_name(mapping.controller)  # ros2_control names a controller's node after it
        required = self.controller_check == REQUIRED
        look_until = deadline if required else min(deadline, time.monotonic() + CONTROLLER_GRACE_S)
        while node not in self.node_names():
            if time.monotonic() >= look_until:
                if required:
                    raise LayoutError(
                        f"controller_check is required, but no node {node} (controller {mapping.controller}) is in "
                        f"the graph within input_timeout {self.input_timeout:g} s"
                    )
                self.get_logger().info(f"no node {node} in the graph: command.joints is not checked against it")
                return
            time.sleep(GRAPH_POLL_S)
        declared, why = self.controller_joints(node, max(deadline - time.monotonic(), 1.0))
        if declared is None:
            if required:
                raise LayoutError(f"controller_check is required, but controller {node} {why}")
            self.get_logger().warning(f"controller {node} {why}: command.joints is not checked against it")
            return
        check_controller_joints(mapping, declared)
        self.get_logger().info(f"controller {node} declares the joints of command.joints, in their order")

    def node_names(self) -> set[str]:
        return {f"{ns.rstrip('/')}/{name}" for name, ns in self.get_node_names_and_namespaces()}

    def controller_joints(self, node: str, timeout_s: float) -> tuple[list[str] | None, str]:
        """The ``joints`` parameter of ``node`` (None and why not). A node of its own asks: configure runs on the
        bridge's executor thread, which cannot serve the answer meanwhile."""
        asker = Node(
            f"{self.get_name()}_controller_check",
            namespace=self.get_namespace(),
            context=self.context,
            use_global_arguments=False,
            start_parameter_services=False,
            enable_rosout=False,
        )
        executor = SingleThreadedExecutor(context=self.context)
        try:
            executor.add_node(asker)
            deadline = time.monotonic() + timeout_s
            client = AsyncParameterClient(asker, node)
            if not client.wait_for_services(timeout_sec=timeout_s):
                return None, f"does not answer get_parameters within {timeout_s:.3g} s"
            future = client.get_parameters(["joints"])
            executor.spin_until_future_complete(future, timeout_sec=max(deadline - time.monotonic(), 0.1))
            if not future.done() or future.result() is None:
                return None, f"does not answer get_parameters within {timeout_s:.3g} s"
            values = future.result().values
            if not values or values[0].type != ParameterType.PARAMETER_STRING_ARRAY:
                return None, "declares no 'joints' (a list of joint names)"
            return list(values[0].string_array_value), ""
        finally:
            executor.shutdown(timeout_sec=1.0)
            asker.destroy_node()

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        with self.lock:
            self.state, self.startup_pending = ACTIVE, True
        self.get_logger().info("active: observations flow; the safe command once the inputs are healthy; "
                               "policy commands once enabled (~/enable)")  # fmt: skip
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        with self.lock:
            self.state, self.startup_pending = INACTIVE, False
            self.disable("deactivated")
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        with self.lock:
            self.hot.unsubscribe(list(self.inputs))
            if self.estop_sub is not None:
                self.destroy_subscription(self.estop_sub)
            if self.command_pub is not None:
                self.destroy_publisher(self.command_pub)
            self.inputs, self.estop_sub, self.command_pub, self.watchdog = {}, None, None, None
            self.robot, self.builder, self.tick_topic, self.safe_command = None, None, "", None
            self.state, self.sent_any, self.last_sent, self.estopped = UNCONFIGURED, False, None, False
        return TransitionCallbackReturn.SUCCESS

    # -- inputs (main thread), the e-stop and the enable service (executor thread) ----------------
    def on_input(self, topic: str, raw: bytes) -> None:
        robot, watchdog, now = self.robot, self.watchdog, time.monotonic()
        if robot is None or watchdog is None:
            return
        problem, values, msg = "", {}, None
        try:
            kind = robot.observation.topics[topic]
            msg = cdr.decoded(kind, raw, MESSAGE_CLASSES[kind])
            values = robot.observation.read(topic, msg)
        except SampleError as err:
            problem = str(err)
        joints = robot.command.joints
        with self.lock:
            self.values.update(values)
            watchdog.seen(topic, now, problem)
            if msg is not None and topic == self.position_topic:
                try:
                    self.measured = read_joints(msg, joints, "position", topic)
                except SampleError:
                    pass  # the last readable positions stay: what hold_position takes over from
            if msg is not None and robot.safe.needs_velocities and topic == robot.safe.joint_topic:
                try:
                    self.velocities = read_joints(msg, joints, "velocity", topic)
                except SampleError:
                    self.velocities = None  # damping gives such a joint zero effort
            if topic == self.tick_topic:
                self.arrived, self.arrived_at = True, now

    def on_estop(self, msg: Bool) -> None:
        """The e-stop's state: true sends the safe command at once and disables; false lets enable work again."""
        with self.lock:
            if bool(msg.data) == self.estopped:
                return
            self.estopped = bool(msg.data)
            if self.estopped:
                self.enabled, self.ramp, self.startup_pending = False, None, False
                self.send_safe(fresh=True)
        name = self.resolve_topic_name(self.estop_topic)
        if self.estopped:
            message = f"e-stop on {name}: the safe command sent, disabled; enable is refused while it holds"
            self.get_logger().warning(message)
        else:
            message = f"e-stop on {name} released: ~/enable commands again"
            self.get_logger().info(message)
        self.diagnostics.publish(WARN if self.estopped else OK, message, {"estop": self.estopped}, part="estop")

    def on_enable(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        with self.lock:
            if request.data and self.state != ACTIVE:
                response.success, response.message = False, f"cannot enable: the bridge is {self.state}, not active"
            elif request.data and self.estopped:
                response.success, response.message = (
                    False,
                    f"cannot enable: the e-stop on {self.resolve_topic_name(self.estop_topic)} holds (true); "
                    "release it (false) first",
                )
            elif request.data:
                refusal = "" if self.enabled else self.begin_enabled(time.monotonic())
                response.success = not refusal
                if refusal:
                    response.message = f"cannot enable: {refusal}"
                else:
                    faults = self.watchdog.faults if self.watchdog else {}
                    topic = self.resolve_topic_name(self.robot.command.topic) if self.robot else ""
                    response.message = f"enabled: commands on {topic}" + (
                        f" (stop or hold while {', '.join(faults)} unhealthy)" if faults else ""
                    )
            else:
                self.disable("disabled on ~/enable")
                response.success, response.message = (
                    True,
                    "disabled: the safe command was sent" if self.sent_any else "disabled",
                )
        self.get_logger().info(response.message)
        return response

    def begin_enabled(self, now: float) -> str:
        """Enable (the lock held): a fresh observation history, the ramp from the measured pose; why not ("")."""
        robot, builder = self.robot, self.builder
        if robot is None or builder is None:
            return "the bridge is not configured"
        ramp = None
        if robot.safe.ramp_s > 0:
            if self.measured is None:
                return (
                    f"the ramp (command.ramp_s) starts from the joint positions on {self.position_topic}, and none "
                    "were read yet"
                )
            ramp = robot.safe.start_ramp(self.measured, now)
        builder.reset()
        self.enabled, self.ramp, self.startup_pending = True, ramp, False
        self.sent_since_enable, self.safe_command = False, None
        return ""

    def disable(self, why: str) -> None:
        """Stop commanding (the lock held): the safe command once, if any command went out."""
        if self.enabled and self.sent_any:
            self.send_safe(fresh=True)
        if self.enabled:
            self.get_logger().info(f"{why}: no more commands")
        self.enabled, self.ramp = False, None

    def safe_now(self) -> np.ndarray | None:
        """The safe command to send now (the lock held): the behaviour takes over the first time (hold_position
        from the measured positions; without any, the last target sent is held)."""
        robot = self.robot
        if robot is None:
            return None
        if self.safe_command is None:
            try:
                self.safe_command = robot.safe.take_over(self.measured if robot.safe.needs_positions else None)
            except ValueError as err:
                self.warn_throttled(f"safe command ({robot.safe.kind}): {err}; holding the last command sent")
                return self.last_sent
        return self.safe_command.command(self.velocities if robot.safe.needs_velocities else None)

    def send_safe(self, fresh: bool = False) -> None:
        """The safe command, once (the lock held); ``fresh``: the behaviour takes over anew (hold_position
        measures again)."""
        if fresh:
            self.safe_command = None
        out = self.safe_now()
        if out is not None:
            self.publish_command(out)
            self.counts["safe_commands"] += 1

    def warn_throttled(self, message: str) -> None:
        if time.monotonic() - self.last_warning >= LOG_THROTTLE_S:
            self.last_warning = time.monotonic()
            self.get_logger().warning(message)

    # -- the control loop (main thread) ----------------------------------------------------------
    def run(self) -> bool:
        self.hot.start()
        period = 1.0 / self.rate_hz
        next_tick = last_tick = time.monotonic()
        next_tick += period
        fallback = False  # tick_on: ticking on the timer while the topic is silent
        while self.hot.ok() and not self.finished and not self.stopping:
            now = time.monotonic()
            if self.tick_topic:
                silent_for = period if fallback else self.stale_periods * period
                timeout = last_tick + silent_for - now
            else:
                timeout = next_tick - now
            taken, _ = self.hot.wait(timeout)
            for sub, msg in taken:
                if sub is self.selection_sub:
                    self.take_selection(msg)
                elif sub is self.action_sub:
                    self.offer(msg)
                elif (topic := self.inputs.get(sub)) is not None:
                    self.on_input(topic, msg)
                # else: an input taken just before cleanup took it off the control path; unconfigured, it is dropped
            now = time.monotonic()
            if self.tick_topic:
                with self.lock:
                    arrived, self.arrived, since = self.arrived, False, self.arrived_at
                if arrived and now >= next_tick - TICK_ON_SLACK * period:
                    self.tick(now, period, since)
                    last_tick, fallback = now, False
                    next_tick = max(next_tick + period, now + period * (1.0 - TICK_ON_SLACK))
                elif now - last_tick >= (period if fallback else self.stale_periods * period):
                    self.tick(now, period)  # the topic is silent: the watchdog still judges every period
                    last_tick, fallback = now, True
            elif now >= next_tick:
                self.tick(now, period)
                next_tick += period
                if now - next_tick > MAX_CATCH_UP_S:
                    self.counts["skipped_ticks"] += int((now - next_tick) / period) + 1
                    next_tick = now + period
        if self.stopping:
            with self.lock:
                self.disable("shutting down")
            if self.command_pub is not None:
                self.command_pub.wait_for_all_acked(RclDuration(seconds=ACK_WAIT_S))
        self.raise_failed_configure()
        return self.hot.background_error is None

    def take_selection(self, selection: CommitteeSelection) -> None:
        params = from_wire(selection.parameters)
        if params.shape != (self.family.param_dim,) or not np.all(np.isfinite(params)):
            self.get_logger().error(f"ignored selection {selection.sequence}: parameters {params.tolist()}")
            return
        if selection.member != self.gate:
            self.get_logger().info(
                f"member {selection.member} serves task {selection.task_id} (sequence {selection.sequence})"
            )
        self.gate, self.task = selection.member, Task(selection.task_id, params.copy())
        self.task_pub.publish(sim_task_message(self.task, self.gate, selection.sequence))

    def offer(self, raw: bytes) -> None:
        """The selected member's answer to a recent observation: its command goes out at once (while enabled and
        every input is healthy), so the robot acts on it at its next step, as the sim would; a NaN or
        wrong-size action makes the actions unhealthy."""
        try:
            action = cdr.decoded(cdr.ACTION, raw, Action)
        except SampleError as err:
            self.warn_throttled(f"an action that cannot be read: {err}")
            self.counts["ignored_actions"] += 1
            return
        newer = action.step > self.action_step or (action.step == self.action_step and action.member != self.held)
        if action.member != self.gate or action.episode != 0 or not newer or action.step > self.step:
            self.counts["ignored_actions"] += 1
            return
        values = from_wire(action.action)
        now = time.monotonic()
        with self.lock:
            robot, watchdog, builder = self.robot, self.watchdog, self.builder
            if robot is None or watchdog is None or builder is None:
                return
            try:
                target = robot.command.target(values)
            except ValueError as err:
                watchdog.seen(ACTIONS, now, f"member {action.member}: {err}")
                return
            self.action_step, self.held = action.step, action.member
            watchdog.seen(ACTIONS, now)
            if self.enabled and watchdog.healthy and self.state == ACTIVE:
                self.publish_command(self.shaped(robot.command, target, now))
                self.latency.commanded(action.step, time.monotonic())
                builder.record_action(values)
                self.counts["commands"] += 1
                self.sent_since_enable, self.safe_command = True, None

    def shaped(self, mapping: CommandMapping, target: np.ndarray, now: float) -> np.ndarray:
        """A policy's target blended by the enable ramp, then moved at most max_step from the last target sent
        since enable (or the measured positions)."""
        if self.ramp is not None:
            target = self.ramp.blend(target, now)
            if self.ramp.done(now):
                self.ramp = None
        previous = self.last_sent if self.sent_since_enable else None
        if previous is None and mapping.mode == POSITION:
            previous = self.measured
        return mapping.limit_step(target, previous)

    def tick(self, now: float, period: float, since: float | None = None) -> None:
        """One control step: judge the inputs, publish the observation; once after activation the safe command;
        while an input is unhealthy, the safe or the last command. ``since``: when the message that made this tick
        arrived (tick_on); the latency of the command answering it counts from then (else from ``now``)."""
        with self.lock:
            watchdog, robot = self.watchdog, self.robot
            if self.state != ACTIVE or watchdog is None or robot is None:
                return
            changes = watchdog.judge(now, self.stale_periods * period)
            robot_healthy = not set(watchdog.faults) - {ACTIONS}
            if robot_healthy and self.publish_frame():
                self.latency.ticked(self.step, now if since is None else since)
            if self.startup_pending and robot_healthy and self.controller_listens():
                self.startup_pending = False
                self.send_safe(fresh=True)
                self.get_logger().info(
                    f"start-up: the inputs are healthy, sent the safe command ({robot.safe.kind}) on "
                    f"{self.resolve_topic_name(robot.command.topic)}"
                )
            if self.enabled and not watchdog.healthy:
                if self.on_stale == HOLD and self.last_sent is not None:
                    self.publish_command(self.last_sent)
                    self.counts["held_commands"] += 1
                else:
                    self.send_safe()
        for change in changes:
            self.report_input(change)

    def controller_listens(self) -> bool:
        """Every subscriber of the command topic the graph shows is matched (a command would reach it)."""
        publisher, robot = self.command_pub, self.robot
        if publisher is None or robot is None:
            return False
        matched = publisher.get_subscription_count()
        return matched > 0 and matched >= self.count_subscribers(robot.command.topic)

    def publish_frame(self) -> bool:
        """The observation from the newest values, the task and the last action sent (the lock held); whether
        one went out."""
        robot, builder = self.robot, self.builder
        if robot is None or builder is None:
            return False
        try:
            internal = robot.observation.internal(self.task.params if self.task else None, builder.last_action)
        except TermInputError:  # a task slice before the first selection
            self.counts["waiting_for_task"] += 1
            return False
        self.publish_observation(builder.push({**self.values, **internal}))
        return True

    def publish_observation(self, obs: np.ndarray) -> None:
        self.step += 1
        self.obs_pub.publish(cdr.observation_bytes(*wall_stamp(), 0, self.step, obs))
        self.counts["observations"] += 1

    def publish_command(self, command: np.ndarray) -> None:
        robot, publisher = self.robot, self.command_pub
        if robot is None or publisher is None:
            return
        mapping = robot.command
        if mapping.kind == JOINT_TRAJECTORY:
            point = JointTrajectoryPoint(time_from_start=Duration(nanosec=int(1e9 / self.rate_hz)))
            setattr(point, mapping.trajectory_field, to_wire(command))
            msg: Any = JointTrajectory(joint_names=list(mapping.joints), points=[point])
        else:
            msg = cdr.float64_array_bytes(command)
        publisher.publish(msg)
        self.last_sent, self.sent_any = np.array(command), True

    def report_input(self, change: InputChange) -> None:
        if change.healthy:
            self.get_logger().info(change.message)
        else:
            action = "the safe command" if self.on_stale == STOP else "the last command"
            self.get_logger().warning(f"{change.message}: sending {action}" if self.enabled else change.message)
        values = {"input": change.name, "enabled": self.enabled, "on_stale": self.on_stale}
        self.diagnostics.publish(OK if change.healthy else WARN, change.message, values, part="watchdog")

    def close(self) -> None:
        self.hot.close()

    # -- status (executor thread) ----------------------------------------------------------------
    def report_status(self) -> None:
        task, robot = self.task, self.robot
        faults = dict(self.watchdog.faults) if self.watchdog else {}
        values: dict[str, object] = {
            ROLE_KEY: WORLD,
            "mode": "robot",
            "task_id": task.task_id if task else "",
            "selected_member": self.gate,
            "family": self.family.name,
            "lifecycle_state": self.state,
            "configure_error": self.configure_error,
            "enabled": self.enabled,
            "estop": self.estopped,
            "command_topic": self.resolve_topic_name(robot.command.topic) if robot else "",
            "command_mode": robot.command.mode if robot else "",
            "safe": robot.safe.kind if robot else "",
            "tick_on": self.resolve_topic_name(self.tick_topic) if self.tick_topic else "",
            "on_stale": self.on_stale,
            "step": self.step,
            **self.counts,
            **self.latency.summary(),
            "stale_inputs": "; ".join(f"{k}: {v}" for k, v in faults.items()),
        }
        unhealthy = self.state == ACTIVE and bool(faults)
        message = (
            f"{self.state}, {'enabled' if self.enabled else 'disabled'}"
            + (", e-stop holds" if self.estopped else "")
            + (f", unhealthy: {', '.join(faults)}" if unhealthy else "")
        )
        self.diagnostics.publish(WARN if unhealthy or self.estopped else OK, message, values)


def main(argv: list[str] | None = None) -> int:
    return run_node(
        RobotBridgeNode,
        argv,
        "pacman-robot-bridge",
        "Robot bridge: a robot's standard topics to /sim/observation, /pacman/action to its controller's commands.",
    )


if __name__ == "__main__":
    raise SystemExit(main())
