"""A launched graph (pacman-launch in its own process) and a probe node in the calling process that records
topics, publishes tasks and sets parameters over DDS: what the graph tests and the graph benchmarks drive."""

from __future__ import annotations

import faulthandler
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, ShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import SetBool, Trigger

from pacman_msgs.msg import Action, CommitteeSelection, EpisodeResult, Observation, TaskDescriptor
from pacman_ros.nodes.diagnostics import status_name
from pacman_ros.nodes.names import BRIDGE
from pacman_ros.nodes.qos import (
    ACTION_TOPIC,
    DIAGNOSTICS_TOPIC,
    EPISODE_TOPIC,
    OBSERVATION_TOPIC,
    SELECTION_TOPIC,
    TASK_TOPIC,
    TOPIC_QOS,
)
from pacman_ros.nodes.sim_reset import RESET_SERVICE
from pacman_ros.nodes.wire import stamp_now, stamp_seconds

REPO = Path(__file__).resolve().parents[1]
STARTED = re.compile(r"\[launch\] started (\S+) \(pid (\d+)\)")
CLOSE_TIMEOUT_S = 60.0  # a probe closes in well under a second; this long only on the deadlock (Probe.close)
GRAPH_NODES = ("pacman_sim", "pacman_selector", "pacman_policy_0", "pacman_policy_1", "pacman_policy_2")  # k=3
# Deep reader queues: the test process may fall behind a 1 kHz control stream without losing messages.
RECORD = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100_000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def wait_until(condition: Callable[[], Any], timeout_s: float, what: str, poll_s: float = 0.02) -> Any:
    """Poll ``condition`` until it returns something truthy; AssertionError naming ``what`` on timeout."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(poll_s)
    raise AssertionError(f"timed out after {timeout_s:g} s waiting for {what}")


def write_params(
    path: Path,
    committee: Path,
    *,
    task_id: str = "vel_1.500",
    sim: dict | None = None,
    policies: dict[int, dict] | None = None,
    k: int = 3,
) -> Path:
    """A ROS 2 parameter file for the whole graph (shared committee under /**)."""
    doc: dict[str, Any] = {
        "/**": {"ros__parameters": {"committee": str(committee)}},
        "pacman_sim": {"ros__parameters": {"family": "halfcheetah_vel", "mode": "lockstep", **(sim or {})}},
        "pacman_selector": {"ros__parameters": {"task_id": task_id}},
    }
    for member in range(k):
        doc[f"pacman_policy_{member}"] = {"ros__parameters": {"member": member, **(policies or {}).get(member, {})}}
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def collect_lines(stream: IO[str]) -> tuple[list[str], threading.Thread]:
    """The lines of a child's output stream as they come, appended by a daemon thread while the child runs; join
    the thread once the child has exited to have them all."""
    lines: list[str] = []

    def read() -> None:
        for line in stream:
            lines.append(line.rstrip("\n"))

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    return lines, reader


class Graph:
    """``pacman-launch PARAMS`` as a subprocess, its output collected line by line."""

    def __init__(self, params: Path, *args: str, wrap: Sequence[str] = (), env: dict[str, str] | None = None) -> None:
        """``wrap``: a command prefix (``ip netns exec HOST env ...``); ``env``: the launcher's environment."""
        self.process = subprocess.Popen(
            [*wrap, sys.executable, "-m", "pacman_ros.tools.launch", str(params), "--backoff", "0.2", *args],
            cwd=REPO,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
            start_new_session=True,
        )
        assert self.process.stdout is not None
        self.lines, self.reader = collect_lines(self.process.stdout)

    def output(self) -> str:
        return "\n".join(self.lines)

    def wait_line(self, pattern: str, timeout_s: float, after: int = 0) -> re.Match[str]:
        """The first output line (from index ``after``) matching ``pattern``."""
        regex = re.compile(pattern)

        def found() -> re.Match[str] | None:
            return next((m for line in self.lines[after:] if (m := regex.search(line))), None)

        return wait_until(
            found, timeout_s, f"a launcher line matching {pattern!r}; output so far:\n{self.output()[-3000:]}"
        )

    def pids(self) -> dict[str, int]:
        """The latest pid of every node the launcher started."""
        return {m.group(1): int(m.group(2)) for line in list(self.lines) if (m := STARTED.search(line))}

    def stop(self, timeout_s: float = 30.0) -> int:
        """Ctrl-C the launcher and wait for it; its exit code."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
        try:
            return self.process.wait(timeout=timeout_s)
        finally:
            self.kill()

    def kill(self) -> None:
        """Make sure nothing this graph started outlives the test (the launcher and every node it started)."""
        if self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait(timeout=10)
        for pid in self.pids().values():
            try:
                os.killpg(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        self.reader.join(timeout=5)


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:  # a zombie is gone for our purposes
        return f.read().split(")")[-1].split()[0] != "Z"


@contextmanager
def serving_graph(params: Path, probe: Probe, *args: str, member: int = 1) -> Iterator[Graph]:
    """``pacman-launch params`` once ``member`` is acting; on exit the graph is killed and the probe's latched
    descriptor dropped (the next module's graph must not start on it)."""
    mark = len(probe.actions)  # a probe may outlive graphs: only this graph's actions count
    started = time.time()  # and a backlog of the last graph's actions may still arrive after ``mark``
    graph = Graph(params, *args)

    def acting() -> bool:
        recent = probe.actions[max(mark, len(probe.actions) - 50) :]
        return any(a.member == member and stamp_seconds(a.header.stamp) >= started for a in recent)

    try:
        wait_until(
            acting,
            60,
            f"actions of member {member}\n{graph.output()}",
        )
        yield graph
    finally:
        probe.withdraw_task()  # a writer deleted before the graph stops, not while it goes (Probe.close)
        graph.kill()


def rss_mb(pid: int) -> float:
    """Resident memory of process ``pid`` in MB (from /proc)."""
    with open(f"/proc/{pid}/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:")) / 1024


class Probe:
    """A node in the test process (own rclpy context, executor in a thread) that watches the graph."""

    def __init__(self, control: bool = True, namespace: str = "") -> None:
        """``namespace``: watch the graph launched under it (its topics and nodes resolve there; its statuses on
        the absolute /diagnostics are told from other graphs' by the namespace in their names)."""
        self.namespace = namespace
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node(f"pacman_test_probe_{os.getpid()}", namespace=namespace, context=self.context)
        self.observations: list[Observation] = []
        self.actions: list[Action] = []
        self.selections: list[CommitteeSelection] = []
        self.episodes: list[EpisodeResult] = []
        self.statuses: list[DiagnosticStatus] = []
        self.status_stamps: list[float] = []  # the stamp of each status's DiagnosticArray, in step with statuses
        n = self.node
        n.create_subscription(CommitteeSelection, SELECTION_TOPIC, self.selections.append, TOPIC_QOS[SELECTION_TOPIC])
        n.create_subscription(EpisodeResult, EPISODE_TOPIC, self.episodes.append, RECORD)
        n.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diagnostics, RECORD)
        if control:
            self.record_control()
        self.clients: dict[str, AsyncParameterClient] = {}
        self.task_pub = n.create_publisher(TaskDescriptor, TASK_TOPIC, TOPIC_QOS[TASK_TOPIC])
        self.action_pub = n.create_publisher(Action, ACTION_TOPIC, TOPIC_QOS[ACTION_TOPIC])
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(n)
        self.closing = False
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def record_control(self) -> None:
        """Start recording /sim/observation and /pacman/action (this adds a reader to the control stream)."""
        self.node.create_subscription(Observation, OBSERVATION_TOPIC, self.observations.append, RECORD)
        self.node.create_subscription(Action, ACTION_TOPIC, self.actions.append, RECORD)

    def _on_diagnostics(self, array: DiagnosticArray) -> None:
        self.status_stamps.extend([stamp_seconds(array.header.stamp)] * len(array.status))
        self.statuses.extend(array.status)

    def sim_rate(self, seconds: float) -> float:
        """The sim's steps/s over about ``seconds``, from its step counter in two status reports."""

        def report(after: int) -> tuple[int, float] | None:
            for i in range(len(self.statuses) - 1, after - 1, -1):
                if self.statuses[i].name == status_name(self.namespace, "pacman_sim"):
                    values = {kv.key: kv.value for kv in self.statuses[i].values}
                    return int(values["steps"]), self.status_stamps[i]
            return None

        mark = len(self.statuses)
        steps0, t0 = wait_until(lambda: report(mark), 20, "a sim status")
        time.sleep(seconds)
        mark = len(self.statuses)
        steps1, t1 = wait_until(lambda: report(mark), 20, "a sim status")
        return (steps1 - steps0) / (t1 - t0)

    def _spin(self) -> None:
        """Spin until close(). A callback that raises is reported and the probe keeps listening: before, the
        first such error ended this thread in silence, and every later test of the session timed out."""
        while not self.closing and self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.1)
            except (ExternalShutdownException, ShutdownException):
                return
            except Exception as err:
                if self.closing:
                    return
                print(f"test probe: a callback raised {err!r}; still listening", file=sys.stderr)

    def publish_task(
        self, task_id: str = "", parameters: list[float] | None = None, description: str = "", family: str = ""
    ) -> float:
        """Publish a descriptor (once something subscribes); its stamp in seconds."""
        wait_until(lambda: self.task_pub.get_subscription_count() > 0, 30, "a subscriber on /pacman/task")
        msg = TaskDescriptor(task_id=task_id, parameters=parameters or [], description=description, family=family)
        stamp_now(msg.header.stamp)
        self.task_pub.publish(msg)
        return stamp_seconds(msg.header.stamp)

    def parameter_client(self, node: str, timeout_s: float = 20.0) -> AsyncParameterClient:
        """A parameter client of ``node`` whose services are discovered (made once per node)."""
        if node not in self.clients:
            client = AsyncParameterClient(self.node, node)
            assert client.wait_for_services(timeout_sec=timeout_s), f"{node} parameter services"
            self.clients[node] = client
        return self.clients[node]

    def withdraw_task(self) -> None:
        """Drop the latched descriptor this probe holds (a node starting later must not get it); a closed
        probe holds none."""
        if self.closing:
            return
        self.node.destroy_publisher(self.task_pub)
        self.task_pub = self.node.create_publisher(TaskDescriptor, TASK_TOPIC, TOPIC_QOS[TASK_TOPIC])

    def set_checkpoint(self, member: int, path: str, timeout_s: float = 20.0) -> Any:
        """Set pacman_policy_<member>'s checkpoint parameter; the SetParametersResult."""
        future = self.parameter_client(f"pacman_policy_{member}").set_parameters(
            [Parameter("checkpoint", Parameter.Type.STRING, path)]
        )
        wait_until(future.done, timeout_s, "the parameter set to be answered", poll_s=0.0005)
        return future.result().results[0]

    def policy_readers(self) -> set[str]:
        """The policy nodes with a reader on the observation topic now (from the DDS graph)."""
        infos = self.node.get_subscriptions_info_by_topic(OBSERVATION_TOPIC)
        return {info.node_name for info in infos if info.node_name.startswith("pacman_policy_")}

    def describe(self, node: str, timeout_s: float = 20.0) -> dict[str, Any]:
        """Every parameter of ``node`` with its ParameterDescriptor."""
        client = self.parameter_client(node, timeout_s)
        listed = client.list_parameters([], 0)
        names = list(wait_until(lambda: listed.done() and listed.result(), timeout_s, "list_parameters").result.names)
        described = client.describe_parameters(names)
        descriptors = wait_until(lambda: described.done() and described.result(), timeout_s, "describe").descriptors
        return {d.name: d for d in descriptors}

    def call(self, kind: Any, name: str, request: Any, timeout_s: float = 20.0) -> Any:
        """Call service ``name`` (of type ``kind``) once it is there; the response."""
        client = self.node.create_client(kind, name)
        try:
            assert client.wait_for_service(timeout_sec=timeout_s), f"the {name} service"
            future = client.call_async(request)
            wait_until(future.done, timeout_s, f"the answer of {name}")
            return future.result()
        finally:
            self.node.destroy_client(client)

    def reset_sim(self, timeout_s: float = 20.0) -> Any:
        """Call the sim's ~/reset service (std_srvs/Trigger); the response."""
        return self.call(Trigger, RESET_SERVICE, Trigger.Request(), timeout_s)

    def enable_bridge(self, on: bool = True, timeout_s: float = 30.0) -> Any:
        """Call the robot bridge's ~/enable (std_srvs/SetBool); the response."""
        return self.call(SetBool, f"/{BRIDGE}/enable", SetBool.Request(data=on), timeout_s)

    def wait_all_reporting(self, timeout_s: float = 10.0, names: tuple[str, ...] = GRAPH_NODES, what: str = "") -> None:
        """Until every node in ``names`` publishes a status from now on: all up, none still loading."""
        mark = len(self.statuses)
        for name in names:
            wait_until(lambda: self.status(name, after=mark), timeout_s, f"a status of {name}{what}")

    def status(self, name: str, after: int = 0) -> dict[str, str] | None:
        """The values of the latest periodic status of node ``name`` (from index ``after``)."""
        for status in reversed(self.statuses[after:]):
            if status.name == status_name(self.namespace, name):
                return {kv.key: kv.value for kv in status.values}
        return None

    def active_status(self, name: str, after: int = 0, timeout_s: float = 30.0) -> dict[str, str]:
        """The first status of node ``name`` (from index ``after``) sent once it is active: one sent before it
        configured has no member loaded (no sha256), and a node reports every second from start-up."""
        return wait_until(
            lambda: (s := self.status(name, after=after)) is not None and s["lifecycle_state"] == "active" and s,
            timeout_s,
            f"a status of {name}, active",
        )

    def events(self, name: str, after: int = 0) -> list[DiagnosticStatus]:
        return [s for s in self.statuses[after:] if s.name == status_name(self.namespace, name)]

    def close(self) -> None:
        """Stop the spin thread before the node goes: destroying a node whose entities the thread's wait set
        still holds hung a worker of the suite for good (the thread stuck in rclpy's EventHandler.__exit__).

        Close a probe of one graph before stopping the graph. Fast DDS 2.14 can deadlock a participant that
        takes remote writers away while a remote participant's lease check runs (eProsima/Fast-DDS#6502:
        the receive thread holds the discovery lock and waits for the event thread, which waits for the
        lock). Its next writer deletion then waits for ever, holding the GIL: beside two busy loops this hung
        a worker of the suite, closing the Meta-World test's probe just after its graph stopped. A probe that
        is gone before the graph stops never takes its writers away. Closing twice does nothing."""
        if self.closing:
            return
        self.closing = True
        self.executor.shutdown()
        self.thread.join(timeout=10)
        # Should the deadlock strike anyway, the deletion holds the GIL and no Python timeout can fire: the
        # faulthandler's own thread prints every stack and ends the worker, a failure rather than a hang.
        faulthandler.dump_traceback_later(CLOSE_TIMEOUT_S, exit=True)
        try:
            self.node.destroy_node()
            rclpy.try_shutdown(context=self.context)
        finally:
            faulthandler.cancel_dump_traceback_later()
