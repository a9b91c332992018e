"""DDS discovery stays on loopback unless the user chose a range."""

from __future__ import annotations

import os
import subprocess
import sys

from pacman_ros.nodes.ros_defaults import DISCOVERY_RANGE_VAR, apply_ros_defaults

PRINT_RANGE = f"import os; print(os.environ.get({DISCOVERY_RANGE_VAR!r}, ''))"


def test_defaults_to_localhost_and_keeps_a_user_choice() -> None:
    environ: dict[str, str] = {}
    apply_ros_defaults(environ)
    assert environ[DISCOVERY_RANGE_VAR] == "LOCALHOST"
    environ = {DISCOVERY_RANGE_VAR: "SUBNET"}
    apply_ros_defaults(environ)
    assert environ[DISCOVERY_RANGE_VAR] == "SUBNET"


def run_venv_python(environ: dict[str, str]) -> str:
    return subprocess.run(
        [sys.executable, "-c", PRINT_RANGE], env=environ, check=True, capture_output=True, text=True
    ).stdout.strip()


def test_every_venv_interpreter_starts_on_loopback() -> None:
    """make setup's .pth default covers scripts that never call apply_ros_defaults."""
    environ = {k: v for k, v in os.environ.items() if k != DISCOVERY_RANGE_VAR}
    assert run_venv_python(environ) == "LOCALHOST"
    assert run_venv_python({**environ, DISCOVERY_RANGE_VAR: "SUBNET"}) == "SUBNET"
