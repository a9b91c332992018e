"""Suite-wide set-up: DDS on loopback, a ROS domain of each pytest process's own (each worker of -n), and
a check that no DDS packet left loopback while the tests ran. Subprocesses inherit the environment set here. Also the
fixture that keeps MuJoCo's log out of the repository, for every test that makes MuJoCo warn."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from harness.domain import claim_domain_id
from pacman_ros.nodes.ros_defaults import apply_ros_defaults
from tests.support.loopback_guard import LoopbackGuard

pytest_plugins = ["tests.support.graph_fixtures"]  # one tiny committee and one probe for every test that runs the graph

_state: dict[str, object] = {}


@pytest.fixture()
def mujoco_log_here(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """MuJoCo appends its warnings to MUJOCO_LOG.TXT in the working directory: keep that out of the repository."""
    monkeypatch.chdir(tmp_path)
    return tmp_path / "MUJOCO_LOG.TXT"


def pytest_configure(config: pytest.Config) -> None:
    # A suite started from a background job inherits SIGINT ignored, and so would every node and tool it
    # starts: their Ctrl-C tests would test nothing. A handler here is reset to the default in each child.
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    apply_ros_defaults()
    domain, lock = claim_domain_id()
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    _state["lock"] = lock
    if "PYTEST_XDIST_WORKER" in os.environ:  # a worker of pytest -n: the controller's guard watches for all of them
        _state["guard_skipped"] = "the controller watches"
        return
    guard = LoopbackGuard()
    try:
        guard.start()
        _state["guard"] = guard
    except PermissionError:
        _state["guard_skipped"] = "needs root or CAP_NET_RAW"


def pytest_report_header(config: pytest.Config) -> list[str]:
    guard = _state.get("guard")
    watch = (
        f"watching {', '.join(guard.interfaces) or 'no interfaces'} for DDS packets"
        if isinstance(guard, LoopbackGuard)
        else f"loopback guard off ({_state.get('guard_skipped')})"
    )
    return [
        f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']} "
        f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}; {watch}"
    ]


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    guard = _state.pop("guard", None)
    if not isinstance(guard, LoopbackGuard):
        return
    leaked = guard.stop()
    if leaked:
        reporter = session.config.pluginmanager.get_plugin("terminalreporter")
        lines = "\n  ".join(sorted(set(leaked))[:20])
        message = f"DDS traffic left loopback during the tests ({len(leaked)} packets):\n  {lines}"
        if reporter is not None:
            reporter.write_line(message, red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
