"""pacman-launch PARAMS.yaml: the whole graph from one ROS 2 parameter file, one process per node.

The file is an ordinary ROS 2 parameter file (``node_name: ros__parameters: ...``; ``/**`` holds
parameters shared by every node). Its node names say what runs:

    pacman_sim          sim_bridge.node           (pacman-sim)
    pacman_robot_bridge sim_bridge.robot_bridge   (pacman-robot-bridge: a robot in the sim's place, managed)
    pacman_selector     pacman_ros.nodes.selector (pacman-selector)
    pacman_policy_<k>   pacman_ros.nodes.policy   (pacman-policy, member k; one per committee member)

The file may live with other nodes' sections (a robot's drivers: one line names them, and they are left
alone) and address ours with wildcard keys (``/**/pacman_sim:``, or ``/NS/pacman_sim:`` for the graph under
NS); a relative ``committee`` path is relative to the file, not to the working directory. The nodes get the
file as pacman-launch resolved it (written to a scratch directory when that changes anything).

Each node gets ``--ros-args -r __node:=<name> --params-file PARAMS.yaml`` (and ``-r __ns:=/NS`` with
``--namespace NS``: a robot's whole graph under /NS/..., beside other robots' on one domain).
``--only NODE,NODE`` starts a subset, one command per machine of a graph spread over hosts
(docs/deploy.md); the file is still checked as one whole graph. Policy nodes are managed
(lifecycle) nodes: after each start the launcher brings them to active over lifecycle_msgs (configure,
then activate, where the file sets ``autostart: false``, as params/*.yaml do; a node left to autostart
does both itself and the launcher checks it got there), says when all are active, and reports one that
fails to configure (its reason is in its log) and shuts it down, which stops the graph like any
configuration error (exit code 2, no restart). The launcher prefixes each
line a node prints with ``[<name>]``, restarts a node that dies (up to ``--max-restarts`` times, waiting
``--backoff`` seconds doubled at each restart; a node that ran ``--stable`` seconds starts counting
afresh) but not one that exits with code 2 (its configuration is wrong: restarting cannot help), and on
Ctrl-C or SIGTERM stops every node: SIGINT, then SIGTERM and SIGKILL for a node still running after
``--shutdown-timeout`` seconds. Exit code 0 only when every node shut down cleanly; 1 when a node had
to be killed or was given up on; 2 for a bad parameter file.

No orphans: every node the launcher starts is told the launcher's pid (``PACMAN_LAUNCHER_PID``) and
starts through nodes/parent_watch.py, which asks the kernel for SIGTERM when the launcher dies, before
the node's own imports; so a launcher killed by any signal, SIGKILL included, even while its nodes
start, takes them with it. A node started by hand is not affected.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import yaml

from pacman_ros.nodes import parent_watch
from pacman_ros.nodes.names import (
    BRIDGE,
    POLICY_NODES,
    PREFIX,
    SELECTOR,
    SIM,
    checked_namespace,
    policy_member,
    policy_node,
)
from pacman_ros.nodes.ros_defaults import apply_ros_defaults
from pacman_ros.nodes.runner import EXIT_CONFIGURATION
from pacman_ros.tools.extras import require

if TYPE_CHECKING:
    from pacman_ros.tools.lifecycle_manager import LifecycleManager

MODULES = {
    SIM: "sim_bridge.node",
    BRIDGE: "sim_bridge.robot_bridge",
    SELECTOR: "pacman_ros.nodes.selector",
    "policy": "pacman_ros.nodes.policy",
}
WILDCARDS = ("/**", "**")
MAX_BACKOFF_S = 30.0
TERM_WAIT_S = 3.0
POLL_S = 0.1


class LaunchError(Exception):
    """A parameter file the graph cannot start from; the message says what was expected."""


@dataclass
class NodeSpec:
    """One process of the graph."""

    name: str  # ROS node name, also the section of the parameter file and the log prefix
    module: str  # python module started with ``python -m``
    extra_args: list[str] = field(default_factory=list)  # further ROS arguments (e.g. -p member:=0)
    managed: bool = False  # a lifecycle node the launcher brings to active

    def command(self, params_file: Path, namespace: str = "", watched: bool = False) -> list[str]:
        """``python -m MODULE --ros-args ...``; ``namespace`` (absolute, "" for the root) puts the node under it;
        ``watched`` runs MODULE through parent_watch (what the launcher starts: the node dies with it)."""
        remap_ns = ["-r", f"__ns:={namespace}"] if namespace else []
        watch = [parent_watch.__name__] if watched else []
        return [
            sys.executable,
            "-m",
            *watch,
            self.module,
            "--ros-args",
            "-r",
            f"__node:={self.name}",
            *remap_ns,
            "--params-file",
            str(params_file),
            *self.extra_args,
        ]


def section_node(key: str, namespace: str = "") -> str:
    """The node a section key addresses in a graph under ``namespace``: ``/**`` as it is; ``name``, ``/name`` and
    the wildcard keys ``/**/name``, ``/*/name`` name the node; ``/ns/name`` does when ``ns`` is the graph's, else
    it is another node's section, kept under its key (absolute, so no graph node has that name)."""
    if key in WILDCARDS:
        return key
    prefix, _, name = key.lstrip("/").rpartition("/")
    return name if prefix in ("", "**", "*") or f"/{prefix}" == namespace else "/" + key.lstrip("/")


def file_relative(path: Path, key: str, value: Any) -> Any:
    """A parameter's value as the nodes get it: a relative ``committee`` is relative to the file, made absolute."""
    if key == "committee" and isinstance(value, str) and value and not os.path.isabs(value):
        return str((path.resolve().parent / value).resolve())
    return value


def read_params_file(path: Path, namespace: str = "") -> dict[str, dict[str, Any]]:
    """Node name (or wildcard) -> its ros__parameters, checked for the ROS 2 parameter-file shape; sections that
    address the same node (``pacman_sim`` and ``/**/pacman_sim``) merged in file order; ``committee`` paths
    relative to the file made absolute."""
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as err:
        raise LaunchError(f"{path}: cannot read: {err.strerror}") from None
    except yaml.YAMLError as err:
        raise LaunchError(f"{path}: not YAML: {err}") from None
    if not isinstance(doc, dict) or not doc:
        raise LaunchError(f"{path}: expected a mapping of node names to {{ros__parameters: ...}}")
    sections: dict[str, dict[str, Any]] = {}
    for key, body in doc.items():
        name = section_node(str(key), namespace)
        if not isinstance(body, dict) or not isinstance(body.get("ros__parameters"), dict) or len(body) != 1:
            raise LaunchError(f"{path}: section {key!r}: expected exactly one key 'ros__parameters' holding a mapping")
        params = {str(k): file_relative(path, str(k), v) for k, v in body["ros__parameters"].items()}
        sections.setdefault(name, {}).update(params)
    return sections


def plan(path: Path, namespace: str = "") -> list[NodeSpec]:
    """The processes a parameter file describes, after checking it is one consistent graph. Sections of nodes
    that are not the graph's (a robot's drivers, another namespace's nodes) are left to them: one line names them."""
    sections = read_params_file(path, namespace)
    shared: dict[str, Any] = {}
    for wildcard in WILDCARDS:
        shared.update(sections.pop(wildcard, {}))
    others = [name for name in sections if not name.startswith(PREFIX)]
    if others:
        print(f"[launch] {path}: ignoring the sections of other nodes: {', '.join(others)}", file=sys.stderr)
    sections = {name: params for name, params in sections.items() if name not in others}
    specs: list[NodeSpec] = []
    members: dict[int, str] = {}
    for name, params in sections.items():
        if name in (SIM, SELECTOR, BRIDGE):
            specs.append(NodeSpec(name, MODULES[name], managed=name == BRIDGE))
            continue
        k = policy_member(name)
        if k is None:
            raise LaunchError(f"{path}: unknown node {name!r}: expected {SIM} or {BRIDGE}, {SELECTOR}, {POLICY_NODES}")
        member = params.get("member", shared.get("member"))
        if member is not None and member != k:
            raise LaunchError(f"{path}: node {name} sets member {member!r}: expected {k} (the number in its name)")
        members[k] = name
        extra = [] if member is not None else ["-p", f"member:={k}"]
        specs.append(NodeSpec(name, MODULES["policy"], extra, managed=True))
    if SELECTOR not in sections:
        raise LaunchError(f"{path}: no {SELECTOR} section: the graph needs one {SELECTOR}")
    if (SIM in sections) == (BRIDGE in sections):
        raise LaunchError(f"{path}: expected one {SIM} section or one {BRIDGE} section (a robot), not both or none")
    if not members:
        raise LaunchError(f"{path}: no {POLICY_NODES} section: the graph needs one policy node per member")

    def value(node: str, key: str, default: Any = None) -> Any:
        return sections[node].get(key, shared.get(key, default))

    committee = value(SELECTOR, "committee")
    if not committee:
        raise LaunchError(f"{path}: {SELECTOR} has no 'committee' parameter (a committee directory)")
    check_committee(
        path,
        Path(committee),
        members,
        value(SIM, "family", "halfcheetah_vel") if SIM in sections else None,
        {name: value(name, "committee") for name in [*members.values(), *([BRIDGE] if BRIDGE in sections else [])]},
    )
    return specs


def namespaced_params(path: Path, namespace: str, scratch: Path) -> Path:
    """The parameter file the nodes get: each node's section keyed by its name in ``namespace`` (/robot1/pacman_sim:
    ...; ``pacman_sim:`` in the root), sections of one node merged, committee paths absolute; ``path`` itself when
    that changes nothing.

    ROS 2 matches a section to a node's fully qualified name, so ``pacman_sim:`` would no longer reach a
    node remapped to /robot1; the shared ``/**`` section matches everywhere and stays as it is, and so do other
    nodes' sections (absolute keys).
    """
    sections = read_params_file(path, namespace)
    doc = {
        (name if name in WILDCARDS or name.startswith("/") or not namespace else f"{namespace}/{name}"): {
            "ros__parameters": params
        }
        for name, params in sections.items()
    }
    if doc == yaml.safe_load(path.read_text()):
        return path.resolve()
    out = scratch / f"{path.stem}{namespace.replace('/', '.')}.yaml"
    out.write_text(
        f"# {path.resolve()} for the nodes under {namespace or '/'} (written by pacman-launch)\n"
        + yaml.safe_dump(doc, sort_keys=False)
    )
    return out


def select_nodes(specs: list[NodeSpec], only: str) -> list[NodeSpec]:
    """The nodes named in ``only`` (comma-separated; "" for all), refusing names the graph does not have."""
    if not only:
        return specs
    wanted = [name.strip() for name in only.split(",") if name.strip()]
    known = [s.name for s in specs]
    unknown = [name for name in wanted if name not in known]
    if unknown or not wanted:
        raise LaunchError(f"--only {only!r}: expected node names of this graph ({', '.join(known)}); got {unknown}")
    return [s for s in specs if s.name in wanted]


def check_committee(
    path: Path, committee: Path, members: dict[int, str], sim_family: str | None, policy_committees: dict[str, Any]
) -> None:
    """One policy per member of the selector's committee, all on that committee (a robot bridge too), the sim
    (``sim_family``; None: a robot bridge) on its family."""
    from pacman_ros.committee.manifest import ManifestError, load_manifest  # keeps --help fast

    try:
        manifest = load_manifest(committee)
    except ManifestError as err:
        raise LaunchError(f"{path}: {SELECTOR} parameter 'committee': {err}") from None
    expected = set(range(manifest.k))
    if set(members) != expected:
        missing, extra = sorted(expected - set(members)), sorted(set(members) - expected)
        raise LaunchError(
            f"{path}: the committee has {manifest.k} members: expected {policy_node(0)}..{policy_node(manifest.k - 1)}"
            + (f"; missing {missing}" if missing else "")
            + (f"; no member {extra}" if extra else "")
        )
    for name, directory in policy_committees.items():
        if not directory or Path(directory).resolve() != committee.resolve():
            raise LaunchError(
                f"{path}: {name} parameter 'committee' is {directory!r}: expected the selector's {str(committee)!r}"
            )
    if sim_family is not None and sim_family != manifest.family:
        raise LaunchError(
            f"{path}: {SIM} parameter 'family' is {sim_family!r} but the committee serves {manifest.family!r}"
        )


class NodeProcess:
    """One running (or restarting) node process and the thread that prefixes its output."""

    def __init__(self, spec: NodeSpec) -> None:
        self.spec = spec
        self.process: subprocess.Popen[str] | None = None
        self.reader: threading.Thread | None = None
        self.restarts = 0
        self.started_at = 0.0
        self.restart_at: float | None = None

    def running(self) -> bool:
        return self.process is not None and self.process.poll() is None


class Launcher:
    """Starts, watches, restarts and stops the graph's processes."""

    def __init__(
        self,
        specs: list[NodeSpec],
        params_file: Path,
        *,
        max_restarts: int,
        backoff_s: float,
        stable_s: float,
        shutdown_timeout_s: float,
        namespace: str = "",
        out: IO[str] = sys.stdout,
    ) -> None:
        self.children = [NodeProcess(s) for s in specs]
        self.params_file = params_file
        self.max_restarts, self.backoff_s, self.stable_s = max_restarts, backoff_s, stable_s
        self.shutdown_timeout_s = shutdown_timeout_s
        self.out = out
        self.out_lock = threading.Lock()
        self.signals = 0
        self.namespace = namespace
        self.env = dict(os.environ, PYTHONUNBUFFERED="1", **{parent_watch.LAUNCHER_PID_VAR: str(os.getpid())})
        apply_ros_defaults(self.env)
        self.manager: LifecycleManager | None = None

    def say(self, name: str, line: str) -> None:
        with self.out_lock:
            self.out.write(f"[{name}] {line.rstrip()}\n")
            self.out.flush()

    def start(self, child: NodeProcess) -> None:
        child.process = subprocess.Popen(
            child.spec.command(self.params_file, self.namespace, watched=True),
            env=self.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            text=True,
            bufsize=1,
            start_new_session=True,
        )  # Ctrl-C reaches the launcher only: it orders the stop
        child.started_at, child.restart_at = time.monotonic(), None
        child.reader = threading.Thread(target=self.relay, args=(child.spec.name, child.process.stdout), daemon=True)
        child.reader.start()
        self.say("launch", f"started {child.spec.name} (pid {child.process.pid})")
        if self.manager is not None and child.spec.managed:
            self.manager.bring_up(child)

    def relay(self, name: str, stream: IO[str]) -> None:
        for line in stream:
            self.say(name, line)

    def on_signal(self, signum: int, frame: Any) -> None:
        self.signals += 1

    def run(self) -> int:
        """Start every node, keep them running until Ctrl-C / SIGTERM (or a node given up on), stop them."""
        previous = {signum: signal.signal(signum, self.on_signal) for signum in (signal.SIGINT, signal.SIGTERM)}
        if any(c.spec.managed for c in self.children):
            from pacman_ros.tools.lifecycle_manager import LifecycleManager

            self.manager = LifecycleManager(self.say, self.namespace)
        try:
            for child in self.children:
                self.start(child)
            self.say("launch", f"{len(self.children)} nodes from {self.params_file}; Ctrl-C stops them")
            gave_up = False
            while not self.signals and not gave_up:
                time.sleep(POLL_S)
                gave_up = any(not self.watch(child) for child in self.children)
            clean = self.shutdown()
        finally:
            if self.manager is not None:
                self.manager.close()
            for signum, handler in previous.items():
                signal.signal(signum, handler)
        return 0 if clean and not gave_up else 1

    def watch(self, child: NodeProcess) -> bool:
        """Restart a child that died, with backoff; False when it must not or cannot be restarted."""
        assert child.process is not None
        now = time.monotonic()
        rc = child.process.poll()
        if rc is None:
            if child.restarts and now - child.started_at > self.stable_s:
                child.restarts = 0
            return True
        if child.restart_at is None:
            name = child.spec.name
            if rc == EXIT_CONFIGURATION:
                self.say("launch", f"{name} exited with code {rc} (configuration error): not restarting it")
                return False
            if child.restarts >= self.max_restarts:
                self.say("launch", f"{name} exited with code {rc}: giving up after {child.restarts} restarts")
                return False
            delay = min(self.backoff_s * 2**child.restarts, MAX_BACKOFF_S)
            child.restart_at = now + delay
            self.say(
                "launch",
                f"{name} exited with code {rc}: restarting it in {delay:g} s "
                f"(restart {child.restarts + 1} of at most {self.max_restarts})",
            )
        elif now >= child.restart_at:
            child.restarts += 1
            self.start(child)
        return True

    def shutdown(self) -> bool:
        """SIGINT every node, then SIGTERM, then SIGKILL; True if all exited by themselves with code 0."""
        running = [c for c in self.children if c.running()]
        self.say("launch", f"stopping {len(running)} nodes")
        for child in running:
            self.signal_group(child, signal.SIGINT)
        seen = self.signals
        clean = self.wait_all(running, self.shutdown_timeout_s, stop_on_signal=seen)
        for sig, wait_s in ((signal.SIGTERM, TERM_WAIT_S), (signal.SIGKILL, TERM_WAIT_S)):
            late = [c for c in running if c.running()]
            if not late:
                break
            clean = False
            for child in late:
                self.say("launch", f"{child.spec.name} still running: sending {signal.Signals(sig).name}")
                self.signal_group(child, sig)
            self.wait_all(late, wait_s, stop_on_signal=None)
        for child in running:
            assert child.process is not None
            rc = child.process.returncode
            if rc != 0:
                clean = False
                self.say("launch", f"{child.spec.name} exited with code {rc}")
            if child.reader is not None:
                child.reader.join(timeout=1.0)
        self.say("launch", "all nodes stopped" + ("" if clean else " (not all cleanly)"))
        return clean

    def wait_all(self, children: list[NodeProcess], timeout_s: float, stop_on_signal: int | None) -> bool:
        """Wait for the children to exit; a further Ctrl-C (when ``stop_on_signal`` is set) cuts the wait short."""
        deadline = time.monotonic() + timeout_s
        while any(c.running() for c in children) and time.monotonic() < deadline:
            if stop_on_signal is not None and self.signals > stop_on_signal:
                return False
            time.sleep(POLL_S / 2)
        return not any(c.running() for c in children)

    @staticmethod
    def signal_group(child: NodeProcess, sig: int) -> None:
        assert child.process is not None
        try:
            os.killpg(child.process.pid, sig)
        except ProcessLookupError:
            pass


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="pacman-launch",
        description="Start the pacman graph (sim, selector, one policy per member) from one ROS 2 parameter file.",
    )
    parser.add_argument("params", type=Path, help="ROS 2 parameter file, e.g. params/halfcheetah_vel.yaml")
    parser.add_argument("--max-restarts", type=int, default=5, help="restarts of one node before giving up (default 5)")
    parser.add_argument("--backoff", type=float, default=0.5, help="seconds before the first restart, doubled at each")
    parser.add_argument(
        "--stable", type=float, default=30.0, help="seconds of running that reset a node's restart count"
    )
    parser.add_argument(
        "--shutdown-timeout",
        type=float,
        default=10.0,
        help="seconds a node gets to exit after SIGINT before SIGTERM, then SIGKILL",
    )
    parser.add_argument(
        "--namespace",
        default="",
        help="ROS namespace of the whole graph, e.g. robot1: topics /robot1/pacman/task, ... (default: the root)",
    )
    parser.add_argument(
        "--only",
        default="",
        metavar="NODE,NODE",
        help=f"start only these nodes of the file, e.g. {SIM},{SELECTOR} (a graph over several hosts)",
    )
    parser.add_argument("--dry-run", action="store_true", help="check the file and print the commands; start nothing")
    args = parser.parse_args(argv)
    if args.max_restarts < 0 or args.backoff < 0 or args.stable <= 0 or args.shutdown_timeout <= 0:
        parser.error("--max-restarts and --backoff must be >= 0, --stable and --shutdown-timeout > 0")
    try:
        namespace = checked_namespace(args.namespace)
        specs = select_nodes(plan(args.params, namespace), args.only)
    except (LaunchError, ValueError) as err:
        parser.error(str(err))
    except KeyboardInterrupt:  # Ctrl-C before anything started
        return 130
    if any(spec.module == MODULES[SIM] for spec in specs):  # a robot's base install: name the extra, start nothing
        require("pacman-launch", "sim")
    if args.dry_run:  # the printed commands run after this process: a parameter file written for them is kept
        kept = Path(tempfile.mkdtemp(prefix="pacman-launch-"))
        params_file = namespaced_params(args.params, namespace, kept)
        if params_file == args.params.resolve():
            kept.rmdir()
        for spec in specs:
            print(" ".join(spec.command(params_file, namespace)))
        return 0
    with tempfile.TemporaryDirectory(prefix="pacman-launch-") as scratch:
        params_file = namespaced_params(args.params, namespace, Path(scratch))
        return Launcher(
            specs,
            params_file,
            max_restarts=args.max_restarts,
            backoff_s=args.backoff,
            stable_s=args.stable,
            shutdown_timeout_s=args.shutdown_timeout,
            namespace=namespace,
        ).run()


if __name__ == "__main__":
    raise SystemExit(main())
