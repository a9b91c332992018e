"""No orphans: a launcher killed by any signal, SIGKILL included, takes its nodes with it; a node
started by hand lives on when whatever started it goes away."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from harness.graph import REPO, Graph, Probe, alive, serving_graph, wait_until, write_params

EXIT_TIMEOUT_S = 30.0  # generous: the test waits for the exits; how long they took is printed, not asserted
HAND_STARTED_S = 2.0  # how long a hand-started node must outlive its parent
QUIET = "start_new_session=True, stdout=s.DEVNULL, stderr=s.DEVNULL"  # the node holds none of the parent's pipes


def kill_the_launcher(graph: Graph, pids: dict[str, int], what: str) -> None:
    """SIGKILL ``graph``'s launcher; every node in ``pids`` must exit (each is sent SIGTERM by the kernel)."""
    os.kill(graph.process.pid, signal.SIGKILL)
    killed = time.monotonic()
    try:
        wait_until(
            lambda: not any(alive(p) for p in pids.values()), EXIT_TIMEOUT_S, f"every {what} to exit", poll_s=0.01
        )
    except AssertionError as err:
        raise AssertionError(
            f"{err} after SIGKILL to the launcher: alive {[n for n, p in pids.items() if alive(p)]}"
        ) from None
    print(f"all {len(pids)} {what}s gone {time.monotonic() - killed:.2f} s after SIGKILL to the launcher")


def test_every_node_exits_after_a_sigkilled_launcher(tmp_path: Path, committee: Path, probe: Probe) -> None:
    params = write_params(tmp_path / "graph.yaml", committee)
    with serving_graph(params, probe) as graph:
        pids = graph.pids()
        assert len(pids) == 5 and all(alive(p) for p in pids.values())
        kill_the_launcher(graph, pids, "node")


def test_nodes_still_starting_exit_with_a_sigkilled_launcher(tmp_path: Path, committee: Path) -> None:
    """Killed as soon as it has started its nodes, while they still import rclpy: none may be left behind."""
    params = write_params(tmp_path / "graph.yaml", committee)
    graph = Graph(params)
    try:
        graph.wait_line(r"started pacman_policy_2 \(pid", 30)
        pids = graph.pids()
        assert len(pids) == 5
        kill_the_launcher(graph, pids, "starting node")
    finally:
        graph.kill()


def test_a_node_started_by_hand_outlives_the_process_that_started_it(committee: Path, probe: Probe) -> None:
    node = [sys.executable, "-m", "pacman_ros.nodes.selector", "--ros-args", "-p", f"committee:={committee}"]
    # A parent that starts the node and exits at once: the node is re-parented, as after a closed shell.
    parent = subprocess.run(
        [sys.executable, "-c", f"import subprocess as s; print(s.Popen({node!r}, {QUIET}).pid)"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=30,
    )
    pid = int(parent.stdout.strip())
    try:
        mark = len(probe.statuses)
        wait_until(
            lambda: any(s.name == "pacman_selector" for s in probe.statuses[mark:]),
            30,
            "the hand-started selector's status",
        )
        time.sleep(HAND_STARTED_S)
        assert alive(pid), "a node without a launcher must not die with its parent"
    finally:
        os.kill(pid, signal.SIGKILL)
