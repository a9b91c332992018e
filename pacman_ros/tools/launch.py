"""pacman-launch PARAMS.yaml: the whole graph from one ROS 2 parameter file, one process per node (``--composed``:
one process for all the members' policy nodes, nodes/policy_host.py).

What the file may hold and which processes it describes is tools/launch_plan.py's (checked before any node
starts; a bad file exits 2). This module starts those processes and supervises them, and follows a committee
that grows while it runs: a policy node for each member its manifest gains (tools/launch_growth.py).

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
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from pacman_ros.nodes import parent_watch
from pacman_ros.nodes.names import POLICY_HOST, SELECTOR, SIM, checked_namespace, policy_member
from pacman_ros.nodes.ros_defaults import apply_ros_defaults
from pacman_ros.nodes.runner import EXIT_CONFIGURATION
from pacman_ros.tools.extras import require
from pacman_ros.tools.launch_growth import FOLLOW_S, ManifestFollower
from pacman_ros.tools.launch_plan import (
    MODULES,
    LaunchError,
    NodeSpec,
    committee_of,
    composed,
    member_spec,
    namespaced_params,
    plan,
    read_params_file,
    select_nodes,
)

if TYPE_CHECKING:
    from pacman_ros.tools.lifecycle_manager import LifecycleManager

# This module's own, and the plan's names that tests/robot/ still imports from here.
__all__ = ["Launcher", "NodeProcess", "main", "LaunchError", "plan", "read_params_file"]
MAX_BACKOFF_S = 30.0
TERM_WAIT_S = 3.0
POLL_S = 0.1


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
        follow: Path | None = None,
        out: IO[str] = sys.stdout,
    ) -> None:
        """``follow``: the committee whose manifest the launcher follows, a policy node per member as it grows
        (tools/launch_growth.py); None: the nodes of ``specs`` only (a graph spread with --only)."""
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
        running = {m for s in specs for name in [s.name, *s.hosted] if (m := policy_member(name)) is not None}
        self.follower = ManifestFollower(follow, running) if follow is not None else None
        self.followed_at = 0.0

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
                self.follow_growth()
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

    def follow_growth(self) -> None:
        """Once a second: a policy node for each member the committee gained, none for one it lost."""
        now = time.monotonic()
        if self.follower is None or now - self.followed_at < FOLLOW_S:
            return
        self.followed_at = now
        gained, lost, broken = self.follower.changes()
        if broken:
            self.say("launch", f"the committee's manifest does not load, the nodes stay as they are: {broken}")
        for member in gained:
            self.say("launch", f"the committee grew: member {member}")
            grown = NodeProcess(member_spec(member))
            self.children.append(grown)
            self.start(grown)
        for member in lost:
            child = next((c for c in self.children if policy_member(c.spec.name) == member), None)
            if child is None:  # served by the --composed host with the others: it stands by until a relaunch
                self.say("launch", f"the committee no longer has member {member}: {POLICY_HOST} keeps its node")
                continue
            self.children.remove(child)
            self.say("launch", f"the committee no longer has member {member}: stopping {child.spec.name}")
            threading.Thread(target=self.retire, args=(child,), daemon=True).start()

    def retire(self, child: NodeProcess) -> None:
        """Stop one node as shutdown stops them all: SIGINT, then SIGTERM, then SIGKILL."""
        steps = ((signal.SIGINT, self.shutdown_timeout_s), (signal.SIGTERM, TERM_WAIT_S), (signal.SIGKILL, TERM_WAIT_S))
        for sig, wait_s in steps:
            if not child.running():
                break
            self.signal_group(child, sig)
            self.wait_all([child], wait_s, stop_on_signal=None)
        assert child.process is not None
        self.say("launch", f"{child.spec.name} stopped (exit code {child.process.returncode})")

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
    parser.add_argument(
        "--composed",
        action="store_true",
        help=f"serve the members' policy nodes from one process, {POLICY_HOST} (pacman-policies): each still its "
        "own managed node, at a fraction of the memory and CPU (docs/graph.md)",
    )
    parser.add_argument("--dry-run", action="store_true", help="check the file and print the commands; start nothing")
    args = parser.parse_args(argv)
    if args.max_restarts < 0 or args.backoff < 0 or args.stable <= 0 or args.shutdown_timeout <= 0:
        parser.error("--max-restarts and --backoff must be >= 0, --stable and --shutdown-timeout > 0")
    try:
        namespace = checked_namespace(args.namespace)
        planned = plan(args.params, namespace)
        specs = select_nodes(composed(planned) if args.composed else planned, args.only)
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
            follow=None if args.only else committee_of(args.params, namespace),
        ).run()


if __name__ == "__main__":
    raise SystemExit(main())
