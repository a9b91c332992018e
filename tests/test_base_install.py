"""The base install is what a robot needs: a fresh venv with `pip install pacman-ros` and no extra runs the
selector and a policy node over DDS, and a training or simulator command there names the extra it needs (exit 2).

The venv is made by pip alone, from the wheels `make setup` keeps in build/wheels, with no index: no network,
and no torch or MuJoCo lent by a shared site-packages. pacman_msgs comes in as the project's dependency, from the
wheel its own PEP 517 build wrote there (msgs/pyproject.toml); the project venv runs that same wheel.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from harness.graph import Probe, wait_until
from pacman_msgs.msg import Observation
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.nodes.qos import OBSERVATION_TOPIC, TOPIC_QOS

REPO = Path(__file__).resolve().parents[1]
WHEELS = REPO / "build" / "wheels"
COMMITTEE = REPO / "committees" / "halfcheetah_vel"
TASK, TASK_VELOCITY = "vel_1.500", 1.5
NOT_IN_BASE = ("torch", "mujoco", "gymnasium", "ray", "matplotlib", "sklearn", "metaworld", "transformers")


def _source_copy(target: Path) -> Path:
    """What the project's wheel is built from, outside the checkout (a build there would write into it)."""
    target.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, target / name)
    for name in ("pacman_ros", "sim_bridge"):
        shutil.copytree(REPO / name, target / name, ignore=shutil.ignore_patterns("__pycache__"))
    return target


@pytest.fixture(scope="module")
def base_venv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A venv holding the base install (pacman_msgs with it), nothing else."""
    if not any(WHEELS.glob("pacman_msgs-*.whl")):
        pytest.skip("no wheelhouse with pacman_msgs yet: run make setup")
    root = tmp_path_factory.mktemp("base")
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    # The project's wheel is built with this venv's setuptools (no isolated build environment to set up), then
    # installed with its base dependencies alone into the new venv.
    dist = root / "dist"
    pip = [sys.executable, "-m", "pip", "-q"]
    built = subprocess.run(
        [*pip, "wheel", "--no-deps", "--no-build-isolation", "-w", str(dist), str(_source_copy(root / "src"))],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert built.returncode == 0, built.stderr[-3000:]
    offline = ["--no-index", "--find-links", str(WHEELS), "--no-compile"]
    install = [*pip, "--python", str(venv / "bin" / "python"), "install", *offline, *map(str, dist.glob("*.whl"))]
    done = subprocess.run(install, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"base install failed (wheels older than pyproject.toml?):\n{done.stderr[-3000:]}"
    return venv


@pytest.fixture()
def nodes(base_venv: Path, tmp_path: Path) -> Iterator[int]:
    """The selector and the member it picks for TASK, started from the base venv's own console scripts."""
    member = load_manifest(COMMITTEE).select(np.array([TASK_VELOCITY])).member
    committee = f"committee:={COMMITTEE}"
    commands = [
        [base_venv / "bin" / "pacman-selector", "--ros-args", "-p", committee, "-p", f"task_id:={TASK}"],
        [base_venv / "bin" / "pacman-policy", "--ros-args", "-p", committee, "-p", f"member:={member}"],
    ]
    logs = [open(tmp_path / f"node{i}.log", "w") for i in range(len(commands))]  # noqa: SIM115
    processes = [
        subprocess.Popen([str(c) for c in command], stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        for command, log in zip(commands, logs)
    ]
    try:
        yield member
    finally:
        for p in processes:
            p.terminate()
        for p in processes:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
        for log in logs:
            log.close()


def test_the_base_install_has_no_training_stack(base_venv: Path) -> None:
    code = "import importlib.util as u, sys; sys.exit(', '.join(m for m in sys.argv[1:] if u.find_spec(m)) or None)"
    done = subprocess.run([base_venv / "bin" / "python", "-c", code, *NOT_IN_BASE], capture_output=True, text=True)
    assert done.returncode == 0, f"the base install holds {done.stderr.strip()}"


def test_the_nodes_start_with_pacman_msgs_from_its_own_wheel(base_venv: Path) -> None:
    code = "import importlib.metadata as m, pacman_msgs.msg; print(m.version('pacman-msgs'))"
    done = subprocess.run([base_venv / "bin" / "python", "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.strip() == "0.1.0", done.stderr
    for command in ("pacman-policy", "pacman-selector", "pacman-robot-bridge"):
        done = subprocess.run([base_venv / "bin" / command, "--help"], capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, f"{command} --help: {done.stderr[-2000:]}"


def test_selector_and_policy_serve_a_task_from_the_base_install(nodes: int, probe: Probe) -> None:
    member = nodes
    mark_selections, mark_actions = len(probe.selections), len(probe.actions)
    wait_until(
        lambda: any(s.member == member for s in probe.selections[mark_selections:]), 60, "the base selector's choice"
    )
    observations = probe.node.create_publisher(Observation, OBSERVATION_TOPIC, TOPIC_QOS[OBSERVATION_TOPIC])
    try:
        step = [0]

        def answered() -> bool:  # one observation per poll until the member answers one
            msg = Observation(episode=0, step=step[0], observation=[0.0] * 17)
            observations.publish(msg)
            step[0] += 1
            return any(a.member == member for a in probe.actions[mark_actions:])

        wait_until(answered, 60, f"an action of member {member} from the base install", poll_s=0.1)
    finally:
        probe.node.destroy_publisher(observations)


def test_a_training_or_sim_command_names_the_extra_it_needs(base_venv: Path) -> None:
    sim_graph = ["--dry-run", str(REPO / "params" / "halfcheetah_vel.yaml")]  # the sim node is in its plan
    for command, extra, args in (
        ("pacman-train", "train", ["--help"]),
        ("pacman-experiment", "experiments", ["--help"]),
        ("pacman-sim", "sim", ["--help"]),
        ("pacman-launch", "sim", sim_graph),
    ):
        done = subprocess.run([base_venv / "bin" / command, *args], capture_output=True, text=True, timeout=60)
        assert done.returncode == 2, done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and f"pacman-ros[{extra}]" in lines[0] and "Error" not in lines[0], done.stderr
