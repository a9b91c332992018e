"""pacman-launch's process handling with stand-in nodes: restarts with backoff, giving up, escalation."""

from __future__ import annotations

import io
import os
import signal
import threading
from pathlib import Path

from harness.graph import REPO, alive
from pacman_ros.tools.launch import Launcher
from pacman_ros.tools.launch_plan import NodeSpec

STUB = "tests.graph.stub_nodes"


def launch(names: list[str], stop_after_s: float | None, **options: float) -> tuple[int, str, Launcher]:
    """Run a Launcher over stand-in nodes in this process; Ctrl-C it after ``stop_after_s``."""
    out = io.StringIO()
    settings = dict(max_restarts=2, backoff_s=0.05, stable_s=30.0, shutdown_timeout_s=1.0) | options
    launcher = Launcher([NodeSpec(n, STUB) for n in names], Path("unused.yaml"), out=out, **settings)
    timer = threading.Timer(stop_after_s, os.kill, (os.getpid(), signal.SIGINT)) if stop_after_s else None
    if timer:
        timer.start()
    cwd = os.getcwd()
    os.chdir(REPO)  # the stand-ins run as python -m tests.graph.stub_nodes
    try:
        rc = launcher.run()
    finally:
        os.chdir(cwd)
        if timer:
            timer.cancel()
    return rc, out.getvalue(), launcher


def pids(launcher: Launcher) -> list[int]:
    return [c.process.pid for c in launcher.children if c.process is not None]


def test_ctrl_c_stops_calm_nodes_cleanly_with_prefixed_logs() -> None:
    rc, out, launcher = launch(["calm_a", "calm_b"], stop_after_s=1.5)
    assert rc == 0, out
    assert "[calm_a] calm_a up" in out and "[calm_b] calm_b stopping" in out and "all nodes stopped" in out
    assert not any(alive(pid) for pid in pids(launcher))


def test_a_node_that_ignores_sigint_is_escalated_and_the_exit_code_says_so() -> None:
    rc, out, launcher = launch(["calm_a", "stubborn_b"], stop_after_s=1.5)
    assert rc == 1, out
    assert "stubborn_b still running: sending SIGTERM" in out and "stubborn_b still running: sending SIGKILL" in out
    assert "calm_a still running" not in out
    assert not any(alive(pid) for pid in pids(launcher))


def test_a_crashing_node_is_restarted_with_backoff_then_given_up() -> None:
    rc, out, launcher = launch(["calm_a", "crash_b"], stop_after_s=None)
    assert rc == 1, out
    assert "crash_b exited with code 1: restarting it in 0.05 s (restart 1 of at most 2)" in out
    assert "crash_b exited with code 1: restarting it in 0.1 s (restart 2 of at most 2)" in out
    assert "crash_b exited with code 1: giving up after 2 restarts" in out
    assert not any(alive(pid) for pid in pids(launcher))


def test_a_configuration_error_is_not_restarted() -> None:
    rc, out, _ = launch(["calm_a", "misconfig_b"], stop_after_s=None)
    assert rc == 1 and "misconfig_b exited with code 2 (configuration error): not restarting it" in out, out
    assert "restarting it in" not in out
