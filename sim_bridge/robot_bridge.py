"""pacman-robot-bridge: the sim's place in the graph taken by a robot that speaks standard ROS messages.

At a fixed ``rate_hz`` it assembles the committee's observation from the layout's topics
(sensor_msgs/JointState, sensor_msgs/Imu, nav_msgs/Odometry, geometry_msgs/Twist; ``pacman_ros.robot.layout``)
and publishes it on /sim/observation, as the sim does, so the selector and the policies run unchanged. The
selected member's newest action becomes one command per joint (``pacman_ros.robot.command``) on the
controller's topic: std_msgs/Float64MultiArray on ``<controller>/commands`` (forward_command_controller) or
trajectory_msgs/JointTrajectory on ``<controller>/joint_trajectory`` (joint_trajectory_controller).

Safety: it starts disabled, and no command reaches the robot until ``~/enable`` (std_srvs/SetBool) is called
with true; false sends the safe command once and stops. While an input (a topic, or the actions) is stale or
not a number, each tick sends the safe command (``on_stale: stop``) or the last command (``hold``), and
/diagnostics says which input and why (``pacman_ros.robot.watchdog``). On shutdown (SIGINT, SIGTERM,
deactivate) it sends the safe command, once any command was sent.

A managed (lifecycle) node, like the policies: ``configure`` reads and checks the layout and the command
mapping against the committee's observation and action sizes, waits up to ``input_timeout`` for a message of
every topic, and refuses (logged, on /diagnostics, the node stays unconfigured) a slice that names no topic,
a topic that carries another type, a joint its JointState lacks; ``activate`` starts the observations. A
message that cannot be read while running only makes its input unhealthy.
"""

from __future__ import annotations

import array
import functools
import re
import signal
import threading
import time
from typing import Any

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.duration import Duration as RclDuration
from rclpy.lifecycle import LifecycleState, TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.qos import qos_profile_sensor_data
from rclpy.signals import uninstall_signal_handlers
from rclpy.subscription import Subscription
from rclpy.wait_for_message import wait_for_message
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from pacman_msgs.msg import Action, CommitteeSelection, Observation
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
    NEWEST,
    OBSERVATION_TOPIC,
    SELECTION_TOPIC,
    SIM_TASK_TOPIC,
    create_graph_publisher,
)
from pacman_ros.nodes.runner import ConfigurationError, run_node
from pacman_ros.nodes.sim_status import sim_task_message
from pacman_ros.nodes.wire import from_wire, stamp_now, to_wire
from pacman_ros.robot.command import COMMAND_KEYS, JOINT_TRAJECTORY, ActionMapping, parse_command
from pacman_ros.robot.layout import (
    IMU,
    JOINT_STATE,
    MESSAGE_TYPES,
    ODOMETRY,
    SLICE_KEYS,
    TWIST,
    LayoutError,
    MissingValueError,
    ObservationLayout,
    SampleError,
    parse_layout,
)
from pacman_ros.robot.watchdog import ON_STALE, STOP, InputChange, InputWatchdog, tick_command
from pacman_ros.tasks.family import Task

ACTIONS = ACTION_TOPIC  # the watchdog's name for the committee's actions, beside the layout's topics
MESSAGE_CLASSES: dict[str, Any] = {JOINT_STATE: JointState, IMU: Imu, ODOMETRY: Odometry, TWIST: Twist}
MAX_CATCH_UP_S = 0.1  # late ticks within this are made up at once; a longer stall is skipped (as the sim does)
STATUS_PERIOD_S = 1.0
LOG_THROTTLE_S = 5.0
GRAPH_POLL_S = 0.05
ACK_WAIT_S = 1.0  # how long the safe command at shutdown waits for the controller to acknowledge it
_SLICE_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def _plain(value: Any) -> Any:
    """A parameter value as the layout parsers take it (arrays as lists; not set as None)."""
    return list(value) if isinstance(value, (array.array, tuple)) else value


class RobotBridgeNode(ManagedNode):
    """Observation from the robot's topics to /sim/observation; the selected member's action to the controller."""

    def __init__(self) -> None:
        super().__init__(BRIDGE)
        _, self.manifest, self.family = declare_committee(self)
        self.rate_hz = declare(
            self,
            "rate_hz",
            20.0,
            "Control rate: observations per second (the selected member's answer to each is one command).",
            read_only=True,
            float_range=(0.1, 10_000.0),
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
            "configure: seconds to wait for a first message on every topic of the layout.",
            float_range=(0.0, 3600.0),
        )
        autostart = self.declare_autostart()
        if self.on_stale not in ON_STALE:
            raise ConfigurationError(
                f"parameter 'on_stale' is {self.on_stale!r}: expected one of {', '.join(ON_STALE)}"
            )
        self.add_on_set_parameters_callback(self.on_set_parameters)
        self.add_post_set_parameters_callback(self.on_parameters_set)

        self.lock = threading.Lock()  # between the executor thread (inputs, services, lifecycle) and the ticks
        self.stopping = False  # SIGINT / SIGTERM: send the safe command, then exit
        self.layout: ObservationLayout | None = None
        self.mapping: ActionMapping | None = None
        self.watchdog: InputWatchdog | None = None
        self.inputs: list[Subscription] = []
        self.command_pub: Publisher | None = None
        self.values: dict[str, np.ndarray] = {}  # each slice's latest values
        self.enabled = False
        self.sent_any = False
        self.last_sent: np.ndarray | None = None
        # The member the selection names (main thread), and the last action taken.
        self.gate: int | None = None
        self.task: Task | None = None
        self.action_step, self.held = -1, -1  # the step and member of the last action taken
        self.step = -1  # the step of the observation sent last (one episode, 0, for as long as the node runs)
        self.counts = dict(
            observations=0, commands=0, safe_commands=0, held_commands=0, ignored_actions=0, skipped_ticks=0
        )

        self.hot = HotLoop(self)
        self.diagnostics = Diagnostics(self)
        self.obs_pub = create_graph_publisher(self, Observation, OBSERVATION_TOPIC)
        # The task it follows, latched, as the sim does: a restarted selector resumes it.
        self.task_pub = create_graph_publisher(self, CommitteeSelection, SIM_TASK_TOPIC)
        self.task_pub.publish(sim_task_message(Task("", np.zeros(self.family.param_dim)), None, 0))
        self.obs_msg = Observation(episode=0)
        self.selection_sub = self.hot.subscribe(CommitteeSelection, SELECTION_TOPIC)  # selections come first
        self.hot.subscribe(Action, ACTION_TOPIC, NEWEST)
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

    def layout_parameter(self, name: str, description: str) -> Any:
        """A layout or command key: declared once (read-only, any type: a number or a list), its value."""
        if not self.has_parameter(name):
            self.declare_parameter(
                name, None, ParameterDescriptor(description=description, read_only=True, dynamic_typing=True)
            )
        return _plain(self.get_parameter(name).value)

    def keys(self, prefix: str, keys: tuple[str, ...], what: str) -> dict[str, Any]:
        """The keys under ``prefix`` that the params file sets."""
        values = {key: self.layout_parameter(f"{prefix}.{key}", f"{what}: its {key} (docs/robot.md).") for key in keys}
        return {key: value for key, value in values.items() if value is not None}

    def read_layout(self) -> tuple[ObservationLayout, ActionMapping]:
        """The layout and the command mapping from the parameters (LayoutError naming the key)."""
        names = self.layout_parameter("observation.slices", "The observation's slices, in order.")
        if not isinstance(names, list) or not all(isinstance(n, str) and _SLICE_NAME.match(n) for n in names):
            raise LayoutError(f"observation.slices: expected a list of slice names (letters, digits, _); got {names!r}")
        specs = {
            name: self.keys(f"observation.{name}", SLICE_KEYS, f"Slice {name} of the observation") for name in names
        }
        layout = parse_layout(names, specs)
        layout.check_size(self.family.obs_dim, f"the committee's ({self.family.name})")
        mapping = parse_command(self.keys("command", COMMAND_KEYS, "The command mapping"))
        mapping.check_size(self.family.action_dim, f"the committee's ({self.family.name})")
        return layout, mapping

    # -- lifecycle (executor thread) -------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            layout, mapping = self.read_layout()
            self.check_topics(layout)
        except LayoutError as err:
            return self.configure_failed(str(err))
        with self.lock:
            self.layout, self.mapping = layout, mapping
            self.watchdog = InputWatchdog([*layout.topics, ACTIONS])
            self.values = {}
            self.inputs = [
                self.create_subscription(
                    MESSAGE_CLASSES[kind],
                    topic,
                    functools.partial(self.on_input, topic),
                    qos_profile_sensor_data,
                )
                for topic, kind in layout.topics.items()
            ]
            msg_type = JointTrajectory if mapping.kind == JOINT_TRAJECTORY else Float64MultiArray
            self.command_pub = self.create_publisher(msg_type, mapping.topic, EVENTS)
            self.configured()
        self.get_logger().info(
            f"configured: observation of {layout.size} from {', '.join(layout.topics)} ({layout.sizes()}); commands on "
            f"{self.resolve_topic_name(mapping.topic)} for {', '.join(mapping.joints)}; disabled until ~/enable"
        )
        return TransitionCallbackReturn.SUCCESS

    def check_topics(self, layout: ObservationLayout) -> None:
        """Every topic carries its slice's type and says something within input_timeout; JointStates name every
        joint the layout reads."""
        deadline = time.monotonic() + self.input_timeout
        for topic, kind in layout.topics.items():
            name, wanted = self.resolve_topic_name(topic), MESSAGE_TYPES[kind]
            while True:
                types = dict(self.get_topic_names_and_types()).get(name, [])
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
                layout.read(topic, msg)
            except MissingValueError as err:  # a NaN may pass; a missing joint will not come
                raise LayoutError(str(err)) from None
            except SampleError:
                pass

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.state = ACTIVE
        self.get_logger().info("active: observations flow; commands once enabled (~/enable)")
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        with self.lock:
            self.state = INACTIVE
            self.disable("deactivated")
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        with self.lock:
            for sub in self.inputs:
                self.destroy_subscription(sub)
            if self.command_pub is not None:
                self.destroy_publisher(self.command_pub)
            self.inputs, self.command_pub, self.layout, self.mapping, self.watchdog = [], None, None, None, None
            self.state, self.sent_any, self.last_sent = UNCONFIGURED, False, None
        return TransitionCallbackReturn.SUCCESS

    # -- inputs and the enable service (executor thread) -----------------------------------------
    def on_input(self, topic: str, msg: Any) -> None:
        layout, watchdog, now = self.layout, self.watchdog, time.monotonic()
        if layout is None or watchdog is None:
            return
        try:
            values = layout.read(topic, msg)
        except SampleError as err:
            with self.lock:
                watchdog.seen(topic, now, str(err))
            return
        with self.lock:
            self.values.update(values)
            watchdog.seen(topic, now)

    def on_enable(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        with self.lock:
            if request.data and self.state != ACTIVE:
                response.success, response.message = False, f"cannot enable: the bridge is {self.state}, not active"
            elif request.data:
                self.enabled = True
                faults = self.watchdog.faults if self.watchdog else {}
                topic = self.resolve_topic_name(self.mapping.topic) if self.mapping else ""
                response.success = True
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

    def disable(self, why: str) -> None:
        """Stop commanding (the lock held): the safe command once, if any command went out."""
        if self.enabled and self.sent_any:
            self.send_safe()
        if self.enabled:
            self.get_logger().info(f"{why}: no more commands")
        self.enabled = False

    def send_safe(self) -> None:
        if self.mapping is not None:
            self.publish_command(self.mapping.safe)
            self.counts["safe_commands"] += 1

    # -- the control loop (main thread) ----------------------------------------------------------
    def run(self) -> bool:
        self.hot.start()
        period = 1.0 / self.rate_hz
        next_tick = time.monotonic() + period
        while self.hot.ok() and not self.finished and not self.stopping:
            taken, _ = self.hot.wait(next_tick - time.monotonic())
            for sub, msg in taken:
                if sub is self.selection_sub:
                    self.take_selection(msg)
                else:
                    self.offer(msg)
            now = time.monotonic()
            if now >= next_tick:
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

    def offer(self, action: Action) -> None:
        """The selected member's answer to a recent observation: its command goes out at once (while enabled and
        every input is healthy), so the robot acts on it at its next step, as the sim would; a NaN or
        wrong-size action makes the actions unhealthy."""
        newer = action.step > self.action_step or (action.step == self.action_step and action.member != self.held)
        if action.member != self.gate or action.episode != 0 or not newer or action.step > self.step:
            self.counts["ignored_actions"] += 1
            return
        values = from_wire(action.action)
        with self.lock:
            mapping, watchdog = self.mapping, self.watchdog
            if mapping is None or watchdog is None:
                return
            try:
                command = mapping.command(values)
            except ValueError as err:
                watchdog.seen(ACTIONS, time.monotonic(), f"member {action.member}: {err}")
                return
            self.action_step, self.held = action.step, action.member
            watchdog.seen(ACTIONS, time.monotonic())
            if self.enabled and watchdog.healthy and self.state == ACTIVE:
                self.publish_command(command)
                self.counts["commands"] += 1

    def tick(self, now: float, period: float) -> None:
        """One control step: judge the inputs, publish the observation; while an input is unhealthy, the safe
        or the last command."""
        with self.lock:
            if self.state != ACTIVE or self.watchdog is None or self.layout is None or self.mapping is None:
                return
            changes = self.watchdog.judge(now, self.stale_periods * period)
            if not set(self.watchdog.faults) - {ACTIONS}:
                self.publish_observation(self.layout.assemble(self.values))
            out = tick_command(self.enabled, self.watchdog.healthy, self.last_sent, self.on_stale, self.mapping.safe)
            if out is not None:
                self.publish_command(out)
                self.counts["safe_commands" if out is self.mapping.safe else "held_commands"] += 1
        for change in changes:
            self.report_input(change)

    def publish_observation(self, obs: np.ndarray) -> None:
        self.step += 1
        msg = self.obs_msg
        msg.step = self.step
        msg.observation = to_wire(obs)
        stamp_now(msg.header.stamp)
        self.obs_pub.publish(msg)
        self.counts["observations"] += 1

    def publish_command(self, command: np.ndarray) -> None:
        mapping, publisher = self.mapping, self.command_pub
        if mapping is None or publisher is None:
            return
        if mapping.kind == JOINT_TRAJECTORY:
            point = JointTrajectoryPoint(time_from_start=Duration(nanosec=int(1e9 / self.rate_hz)))
            setattr(point, mapping.trajectory_field, to_wire(command))
            msg: Any = JointTrajectory(joint_names=list(mapping.joints), points=[point])
        else:
            msg = Float64MultiArray(data=to_wire(command))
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
        task = self.task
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
            "command_topic": self.resolve_topic_name(self.mapping.topic) if self.mapping else "",
            "on_stale": self.on_stale,
            "step": self.step,
            **self.counts,
            "stale_inputs": "; ".join(f"{k}: {v}" for k, v in faults.items()),
        }
        unhealthy = self.state == ACTIVE and bool(faults)
        message = f"{self.state}, {'enabled' if self.enabled else 'disabled'}" + (
            f", unhealthy: {', '.join(faults)}" if unhealthy else ""
        )
        self.diagnostics.publish(WARN if unhealthy else OK, message, values)


def main(argv: list[str] | None = None) -> int:
    return run_node(
        RobotBridgeNode,
        argv,
        "pacman-robot-bridge",
        "Robot bridge: a robot's standard topics to /sim/observation, /pacman/action to its controller's commands.",
    )


if __name__ == "__main__":
    raise SystemExit(main())
