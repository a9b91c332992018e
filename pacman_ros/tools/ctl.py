"""pacman-ctl: the operator's tool for a running graph (no ros2 CLI exists on PyPI; this is rclpy only).

    pacman-ctl task --id vel_1.250 | --params 1.25 [--label "my run"] | --description "run fast"
    pacman-ctl swap --member 1 --checkpoint runs/member_1.safetensors
    pacman-ctl status
    pacman-ctl lifecycle pacman_policy_1 [configure|activate|deactivate|cleanup]
    pacman-ctl echo /pacman/selection --count 1
    pacman-ctl enable [--off]          (a robot bridge: no command reaches the robot until enabled)
    pacman-ctl grow [--accept grow_1 | --retry grow_1 | --undo 3]   (a committee that grows: docs/committee.md)

Exit codes: 0 done, 1 the graph refused or did not answer in time, 2 bad command line.
"""

from __future__ import annotations

import argparse
import array
import importlib
import math
import os
import sys
import time
from collections.abc import Callable
from typing import Any

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

from pacman_msgs.msg import Action, CommitteeSelection, EpisodeResult, GrowRequest, Observation, TaskDescriptor
from pacman_msgs.srv import Grow, SelectTask
from pacman_ros.nodes.diagnostics import status_name
from pacman_ros.nodes.graph_parts import missing_parts
from pacman_ros.nodes.names import BRIDGE, POLICY, SELECTOR, checked_namespace, policy_node
from pacman_ros.nodes.qos import (
    ACTION_TOPIC,
    CLOCK_TOPIC,
    DIAGNOSTICS_TOPIC,
    EPISODE_TOPIC,
    EVENTS,
    GROW_TOPIC,
    JOINT_STATES_TOPIC,
    OBSERVATION_TOPIC,
    SELECT_TASK_SERVICE,
    SELECTION_TOPIC,
    SIM_TASK_TOPIC,
    TASK_TOPIC,
    TOPIC_QOS,
    graph_topic,
    qos_for,
)
from pacman_ros.nodes.ros_defaults import apply_ros_defaults
from pacman_ros.nodes.wire import stamp_now
from pacman_ros.tools.args import positive_seconds
from pacman_ros.tools.lifecycle_client import TRANSITIONS, LifecycleClient, LifecycleError

KNOWN_TYPES: dict[str, type] = {
    TASK_TOPIC: TaskDescriptor,
    SELECTION_TOPIC: CommitteeSelection,
    OBSERVATION_TOPIC: Observation,
    ACTION_TOPIC: Action,
    JOINT_STATES_TOPIC: JointState,
    EPISODE_TOPIC: EpisodeResult,
    SIM_TASK_TOPIC: CommitteeSelection,
    GROW_TOPIC: GrowRequest,
    DIAGNOSTICS_TOPIC: DiagnosticArray,
    CLOCK_TOPIC: Clock,
}
LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


class Session:
    """One short-lived rclpy node in a context of its own, spun from the calling thread."""

    def __init__(self, namespace: str = "") -> None:
        """``namespace``: the graph's (pacman-launch --namespace); relative topic and node names resolve in it."""
        apply_ros_defaults()
        self.context = Context()
        rclpy.init(context=self.context)
        self.namespace = namespace
        self.node = Node(f"pacman_ctl_{os.getpid()}", namespace=namespace, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """Serve callbacks until ``done()`` or the timeout (0: no timeout); returns ``done()``."""
        deadline = time.monotonic() + timeout_s if timeout_s > 0 else float("inf")
        while not done() and time.monotonic() < deadline and self.context.ok():
            self.executor.spin_once(timeout_sec=min(0.05, max(deadline - time.monotonic(), 0.0)))
        return done()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def to_plain(value: Any) -> Any:
    """A ROS message as plain dicts, lists and numbers (what yaml can print)."""
    if hasattr(value, "get_fields_and_field_types"):
        return {name: to_plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
    if isinstance(value, bytes):
        return int.from_bytes(value, "little") if len(value) == 1 else list(value)
    if isinstance(value, (list, tuple, array.array)):
        return [to_plain(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def values_of(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


# -- task --------------------------------------------------------------------------------------
def cmd_task(session: Session, args: argparse.Namespace) -> int:
    """Ask the selector's select_task service; print the selection, or the reason for a refusal (exit 1)."""
    client = session.node.create_client(SelectTask, SELECT_TASK_SERVICE)
    if not client.wait_for_service(timeout_sec=args.timeout):
        print(
            f"pacman-ctl: no {client.srv_name} service within {args.timeout:g} s (is pacman-selector running?)",
            file=sys.stderr,
        )
        return 1
    request = SelectTask.Request()
    request.descriptor = TaskDescriptor(
        task_id=args.task_id or args.label or "",
        family=args.family,
        parameters=args.params or [],
        description=args.description or "",
    )
    stamp_now(request.descriptor.header.stamp)
    future = client.call_async(request)
    if not session.spin_until(future.done, args.timeout) or future.result() is None:
        print(f"pacman-ctl: the selector did not answer the descriptor within {args.timeout:g} s", file=sys.stderr)
        return 1
    answer = future.result()
    if not answer.accepted:
        print(f"pacman-ctl: refused: {answer.reason}", file=sys.stderr)
        return 1
    selection = answer.selection
    cover = "covered" if selection.covered else "NOT covered (outside every epsilon-ball: nearest member)"
    print(
        f"task {selection.task_id} -> member {selection.member} ({selection.member_name}), "
        f"distance {selection.distance:.4g}, {cover}, sequence {selection.sequence}"
    )
    return 0


# -- lifecycle ---------------------------------------------------------------------------------
def cmd_lifecycle(session: Session, args: argparse.Namespace) -> int:
    """Print a managed node's state, or make one transition and print where it went (with the node's reason
    for a failed configure, from its /diagnostics event)."""
    events: list[DiagnosticStatus] = []
    name = args.node.lstrip("/")
    event_name = status_name(session.namespace, name, "lifecycle")

    def on_diagnostics(array_msg: DiagnosticArray) -> None:
        events.extend(s for s in array_msg.status if s.name == event_name)

    session.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diagnostics, TOPIC_QOS[DIAGNOSTICS_TOPIC])
    client = LifecycleClient(session.node, name, lambda f, t: session.spin_until(f.done, t))
    try:
        if not client.ready(args.timeout):
            print(f"pacman-ctl: {name} has no lifecycle services within {args.timeout:g} s", file=sys.stderr)
            return 1
        before = client.state(args.timeout)
        if not args.transition:
            print(f"{name}: {before}")
            return 0
        done = client.transition(args.transition, args.timeout)
        after = client.state(args.timeout)
    except LifecycleError as err:
        print(f"pacman-ctl: {err}", file=sys.stderr)
        return 1
    if done:
        print(f"{name}: {before} -> {after}")
        return 0
    if args.transition == "configure":  # the node says why on /diagnostics
        session.spin_until(lambda: bool(events), 1.0)
    reason = f": {events[-1].message}" if events else f" (not a transition out of '{before}')"
    print(f"pacman-ctl: {name} refused '{args.transition}', still {after}{reason}", file=sys.stderr)
    return 1


# -- swap --------------------------------------------------------------------------------------
def cmd_swap(session: Session, args: argparse.Namespace) -> int:
    target = args.node or policy_node(args.member)
    client = AsyncParameterClient(session.node, target)
    if not client.wait_for_services(timeout_sec=args.timeout):
        print(
            f"pacman-ctl: node {target} does not answer parameter requests within {args.timeout:g} s", file=sys.stderr
        )
        return 1
    path = os.path.abspath(args.checkpoint)
    future = client.set_parameters([Parameter("checkpoint", Parameter.Type.STRING, path)])
    if not session.spin_until(future.done, args.timeout):
        print(f"pacman-ctl: {target} did not answer the parameter set within {args.timeout:g} s", file=sys.stderr)
        return 1
    result = future.result().results[0]
    if not result.successful:
        print(f"pacman-ctl: {target} refused {path}: {result.reason}", file=sys.stderr)
        return 1
    print(f"{target}: checkpoint {path} accepted; it acts from the next control step")
    return 0


# -- status ------------------------------------------------------------------------------------
def listen_for_reports(
    session: Session, matched: Callable[[], int], heard_all: Callable[[], bool], duration_s: float, timeout_s: float
) -> None:
    """Listen ``duration_s`` past the last new publisher match and until ``heard_all()``, ``timeout_s`` at most.

    Discovery on a loaded machine can take seconds, and each node's publisher matches on its own: a fixed
    window from start-up would print only the nodes that matched early. A matched node may report a second
    later, and a latched selection may arrive after the reports: ``heard_all`` says when nothing is missing.
    """
    start = time.monotonic()
    seen, last_change = 0, start

    def quiet() -> bool:
        nonlocal seen, last_change
        now = time.monotonic()
        if (count := matched()) != seen:
            seen, last_change = count, now
        return seen > 0 and now - last_change >= duration_s and heard_all()

    session.spin_until(quiet, max(timeout_s, duration_s))


def graph_reporters(session: Session, prefix: str) -> set[str]:
    """Fully qualified names of the nodes in the session's namespace named ``prefix*`` that publish
    /diagnostics (a status's hardware_id names its node)."""
    namespace = session.node.get_namespace()  # "/" or "/robot1"
    return {
        f"{namespace.rstrip('/')}/{info.node_name}"
        for info in session.node.get_publishers_info_by_topic(DIAGNOSTICS_TOPIC)
        if info.node_namespace == namespace and info.node_name.startswith(prefix)
    }


def cmd_status(session: Session, args: argparse.Namespace) -> int:
    node = session.node
    selections: list[CommitteeSelection] = []
    latest: dict[str, DiagnosticStatus] = {}
    events: list[DiagnosticStatus] = []
    episodes: list[EpisodeResult] = []

    ours = status_name(session.namespace, "pacman_")  # the graph's nodes, in its namespace (/diagnostics has all)

    def on_diagnostics(array_msg: DiagnosticArray) -> None:
        for status in array_msg.status:
            if not status.name.startswith(ours):
                continue
            (events.append(status) if ": " in status.name else latest.__setitem__(status.name, status))

    node.create_subscription(CommitteeSelection, SELECTION_TOPIC, selections.append, TOPIC_QOS[SELECTION_TOPIC])
    diagnostics = node.create_subscription(
        DiagnosticArray, DIAGNOSTICS_TOPIC, on_diagnostics, TOPIC_QOS[DIAGNOSTICS_TOPIC]
    )
    node.create_subscription(EpisodeResult, EPISODE_TOPIC, episodes.append, TOPIC_QOS[EPISODE_TOPIC])

    def heard_all() -> bool:
        """Every part of the graph and every pacman node discovered has reported, and a selection the
        selector holds has arrived."""
        heard = {status.hardware_id for status in (*latest.values(), *events)}
        holds = any(values_of(status).get("sequence", "0") != "0" for status in latest.values())
        return (
            not missing_parts(map(values_of, latest.values()))
            and graph_reporters(session, "pacman_") <= heard
            and (bool(selections) or not holds)
        )

    listen_for_reports(session, diagnostics.get_publisher_count, heard_all, args.duration, args.timeout)
    if not latest and not selections:
        print(f"pacman-ctl: no pacman node reported within {args.timeout:g} s", file=sys.stderr)
        return 1
    if missing := missing_parts(map(values_of, latest.values())):
        print(f"pacman-ctl: not heard within {args.timeout:g} s: {'; '.join(missing)}", file=sys.stderr)
    if selections:
        s = selections[-1]
        print(
            f"selection {s.sequence}: task {s.task_id} -> member {s.member} ({s.member_name}), "
            f"distance {s.distance:.4g}, {'covered' if s.covered else 'NOT covered'}"
        )
    else:
        print("selection: none yet")
    for name in sorted(latest):
        status = latest[name]
        v = values_of(status)
        print(f"{name} [{LEVELS.get(status.level[0], '?')}]: {status.message}")
        if "sha256" in v:
            print(f"    checkpoint {v['checkpoint']}\n    sha256 {v['sha256']}  (swaps {v.get('swaps', '0')})")
        if "grow_request" in v:
            print(f"    grow ({v['grow']}): {v['grow_request']} {v['grow_state']}, {v['grow_steps']} steps")
        if "timeouts" in v:
            print(
                f"    timeouts {v['timeouts']}, safe-action steps {v['safe_action_steps']}, "
                f"ignored actions {v['ignored_actions']}, faults {v['faults']}"
            )
            if "last_return" in v:
                print(
                    f"    last episode: task {v['last_task_id']}, member {v['last_member']}, return "
                    f"{v['last_return']}, length {v['last_length']}, success {v['last_success']}"
                )
    for status in events[-5:]:
        print(f"event {status.name} [{LEVELS.get(status.level[0], '?')}]: {status.message}")
    for result in episodes[-5:]:
        print(
            f"episode: task {result.task_id}, member {result.member}, return {result.episode_return:.4f}, "
            f"length {result.length}, success {result.success}"
        )
    return 0


# -- enable ------------------------------------------------------------------------------------
def cmd_enable(session: Session, args: argparse.Namespace) -> int:
    """A robot bridge's ~/enable (std_srvs/SetBool): commands reach the robot only while it is enabled."""
    client = session.node.create_client(SetBool, f"{args.node}/enable")
    if not client.wait_for_service(timeout_sec=args.timeout):
        print(f"pacman-ctl: no {args.node}/enable service within {args.timeout:g} s", file=sys.stderr)
        return 1
    future = client.call_async(SetBool.Request(data=not args.off))
    if not session.spin_until(future.done, args.timeout):
        print(f"pacman-ctl: {args.node} did not answer within {args.timeout:g} s", file=sys.stderr)
        return 1
    answer = future.result()
    print(f"{args.node}: {answer.message}", file=sys.stdout if answer.success else sys.stderr)
    return 0 if answer.success else 1


# -- grow --------------------------------------------------------------------------------------
def grow_line(request: GrowRequest) -> str:
    """One request as one line: where it stands, the task, the gate's scores once known."""
    scores = ""
    if math.isfinite(request.candidate_return):
        scores = f", gate {request.candidate_return:.1f} vs member {request.nearest}'s {request.incumbent_return:.1f}"
    member = f", member {request.member}" if request.member >= 0 else ""
    return (
        f"{request.id} {request.state}: task {request.task_id} (nearest member {request.nearest}, distance "
        f"{request.distance:.4g}), {request.steps_done}/{request.steps_total} steps{member}{scores}: {request.message}"
    )


def cmd_grow(session: Session, args: argparse.Namespace) -> int:
    """The selector's grow requests (/pacman/grow), or one command to its ~/grow: accept, retry, undo."""
    if not (args.accept or args.retry or args.undo is not None):
        heard: dict[str, GrowRequest] = {}

        def on_request(request: GrowRequest) -> None:
            heard[request.id] = request  # the newest state of each

        reader = session.node.create_subscription(GrowRequest, GROW_TOPIC, on_request, TOPIC_QOS[GROW_TOPIC])
        # Listen from the moment the selector's writer is matched (its latched states come then): a fresh participant
        # can take seconds to discover it on a loaded machine, which a fixed window would count as "none".
        if not session.spin_until(lambda: reader.get_publisher_count() > 0, args.timeout):
            print(f"pacman-ctl: nothing publishes {reader.topic_name} within {args.timeout:g} s", file=sys.stderr)
            return 1
        session.spin_until(lambda: False, args.duration)
        for request in heard.values():
            print(grow_line(request))
        if not heard:
            print("no grow requests heard (is the selector's grow parameter ask or auto?)")
        return 0
    client = session.node.create_client(Grow, f"{SELECTOR}/grow")
    if not client.wait_for_service(timeout_sec=args.timeout):
        print(f"pacman-ctl: no {client.srv_name} service within {args.timeout:g} s", file=sys.stderr)
        return 1
    if args.undo is not None:
        request = Grow.Request(command="undo", member=args.undo)
    else:
        request = Grow.Request(command="accept" if args.accept else "retry", id=args.accept or args.retry)
    future = client.call_async(request)
    if not session.spin_until(future.done, args.timeout) or future.result() is None:
        print(f"pacman-ctl: the selector did not answer within {args.timeout:g} s", file=sys.stderr)
        return 1
    answer = future.result()
    if not answer.success:
        print(f"pacman-ctl: refused: {answer.message}", file=sys.stderr)
        return 1
    print(grow_line(answer.request))
    return 0


# -- echo --------------------------------------------------------------------------------------
def topic_type(session: Session, topic: str, timeout_s: float) -> type | None:
    known = graph_topic(topic, session.namespace)
    if known is not None:  # no discovery needed (a discovery-server client sees no graph it does not use)
        return KNOWN_TYPES[known]
    found: list[str] = []

    def discovered() -> bool:
        found[:] = [t for name, types in session.node.get_topic_names_and_types() if name == topic for t in types]
        return bool(found)

    if not session.spin_until(discovered, timeout_s or 5.0):
        return None
    package, _, name = found[0].split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def cmd_echo(session: Session, args: argparse.Namespace) -> int:
    msg_type = topic_type(session, args.topic, args.timeout)
    if msg_type is None:
        print(f"pacman-ctl: no publisher of {args.topic} found", file=sys.stderr)
        return 1
    seen = [0]

    def on_message(msg: Any) -> None:
        seen[0] += 1
        sys.stdout.write(yaml.safe_dump(to_plain(msg), sort_keys=False, default_flow_style=None, width=120) + "---\n")
        sys.stdout.flush()

    qos = qos_for(args.topic, session.namespace) or EVENTS
    session.node.create_subscription(msg_type, args.topic, on_message, qos)
    session.spin_until(lambda: args.count > 0 and seen[0] >= args.count, args.timeout)
    if args.count and seen[0] < args.count:
        print(
            f"pacman-ctl: {seen[0]} of {args.count} message(s) on {args.topic} within {args.timeout:g} s",
            file=sys.stderr,
        )
        return 1
    return 0


def namespace_arg(text: str) -> str:
    """A ROS namespace as ``/name`` (or "" for the root), refused unless every part is a valid name."""
    try:
        return checked_namespace(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="pacman-ctl", description="Control and inspect a running pacman graph.")
    p.add_argument(
        "--namespace",
        default="",
        type=namespace_arg,
        help="the graph's ROS namespace (as given to pacman-launch --namespace); default: the root namespace",
    )
    commands = p.add_subparsers(dest="command", required=True)
    task = commands.add_parser("task", help="ask the selector for a task (pacman/select_task); print its answer")
    given = task.add_mutually_exclusive_group(required=True)
    given.add_argument("--id", dest="task_id", help="a task id of the committee's family, e.g. vel_1.250")
    given.add_argument("--params", type=float, nargs="+", help="the task parameter vector, e.g. 1.25")
    given.add_argument("--description", help="the task in words (embedded by the selector)")
    task.add_argument(
        "--label", default="", help="with --params: your own name for the task, kept on its selection and episodes"
    )
    task.add_argument("--family", default="", help="task family (default: the committee's)")
    task.add_argument("--timeout", type=positive_seconds, default=10.0, help="seconds to wait for the selection")
    swap = commands.add_parser("swap", help="set a policy node's checkpoint parameter (validated by the node)")
    swap.add_argument("--member", type=int, required=True, help=f"member index K (node {POLICY}_K)")
    swap.add_argument("--checkpoint", required=True, help="checkpoint file (made absolute from the current directory)")
    swap.add_argument("--node", default="", help=f"policy node name if not {POLICY}_K")
    swap.add_argument("--timeout", type=positive_seconds, default=10.0, help="seconds to wait for the node")
    status = commands.add_parser("status", help="active member, checkpoints and sha256, rates, last episodes")
    status.add_argument(
        "--duration",
        type=positive_seconds,
        default=2.5,
        help="seconds to listen after the last node is discovered (nodes report every second)",
    )
    status.add_argument(
        "--timeout", type=positive_seconds, default=15.0, help="seconds to listen at most (discovery included)"
    )
    lifecycle = commands.add_parser("lifecycle", help="a managed node's lifecycle state, or one transition")
    lifecycle.add_argument("node", help=f"node name, e.g. {policy_node(1)}")
    lifecycle.add_argument("transition", nargs="?", choices=TRANSITIONS[:-1], help="default: print the state")
    lifecycle.add_argument("--timeout", type=positive_seconds, default=20.0, help="seconds to wait for each answer")
    enable = commands.add_parser("enable", help="enable a robot bridge's commands (--off: disable, the safe command)")
    enable.add_argument("--off", action="store_true", help="disable: the bridge sends the safe command and stops")
    enable.add_argument("--node", default=BRIDGE, help="the bridge's node name")
    enable.add_argument("--timeout", type=positive_seconds, default=10.0, help="seconds to wait for the answer")
    grow = commands.add_parser("grow", help="the selector's grow requests, or accept / retry one, or undo a member")
    act = grow.add_mutually_exclusive_group()
    act.add_argument("--accept", metavar="ID", help="start training an asked request, e.g. grow_1")
    act.add_argument("--retry", metavar="ID", help="train a failed request again (it resumes from its last save)")
    act.add_argument("--undo", type=int, metavar="K", help="remove grown member K (the last member, a grown one)")
    grow.add_argument(
        "--duration", type=positive_seconds, default=3.0, help="seconds to listen once the selector is found"
    )
    grow.add_argument("--timeout", type=positive_seconds, default=10.0, help="seconds to wait for the selector")
    echo = commands.add_parser("echo", help="print the messages of a topic as YAML")
    echo.add_argument("topic", help="topic name, e.g. /pacman/selection")
    echo.add_argument("--count", type=int, default=0, help="stop after N messages (default: run until Ctrl-C)")
    echo.add_argument("--timeout", type=float, default=0.0, help="stop after S seconds (default: no limit)")
    return p


COMMANDS = {
    "task": cmd_task,
    "swap": cmd_swap,
    "status": cmd_status,
    "echo": cmd_echo,
    "lifecycle": cmd_lifecycle,
    "enable": cmd_enable,
    "grow": cmd_grow,
}


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if args.command == "echo" and (args.count < 0 or args.timeout < 0):
        p.error("echo: --count and --timeout must be >= 0")
    if args.command == "echo" and not args.topic.startswith("/"):
        p.error(f"echo: expected an absolute topic name such as /pacman/selection; got {args.topic!r}")
    if args.command == "task" and args.label and not args.params:
        p.error("task: --label names the task of --params; give --params too")
    if args.command == "swap" and args.member < 0:
        p.error(f"swap: --member must be >= 0; got {args.member}")
    session = Session(args.namespace)
    try:
        return COMMANDS[args.command](session, args)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        session.close()


if __name__ == "__main__":
    raise SystemExit(main())
