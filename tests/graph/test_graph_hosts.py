"""One graph over two hosts: the sim and the selector on "robot", the three policies on "compute",
each half started with pacman-launch --only in its own network namespace, joined by a veth pair.

Both ways docs/deploy.md gives to find the other host: static peers (ROS_STATIC_PEERS) and Fast DDS's
discovery server. Fast DDS is kept to UDP (FASTDDS_BUILTIN_TRANSPORTS=UDPv4): two processes on one
machine would otherwise talk over shared memory, past the network under test. The suite's guard
watches the machine's own interfaces meanwhile: a DDS datagram there fails the run.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from harness.graph import REPO, Graph, write_params
from harness.hosts import Host, missing_tools, two_hosts

pytestmark = pytest.mark.skipif(bool(missing_tools()), reason=missing_tools() or "tools present")
ROBOT_NODES, COMPUTE_NODES = "pacman_sim,pacman_selector", "pacman_policy_0,pacman_policy_1,pacman_policy_2"
SERVER_PORT = 11811


def host_env(mode: str, host: Host, peer: Host, server: Host) -> dict[str, str]:
    """What a user sets on each machine (docs/deploy.md) for one of the two discovery modes."""
    env = {
        "ROS_DOMAIN_ID": os.environ["ROS_DOMAIN_ID"],
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
    }
    if mode == "static_peers":
        env["ROS_STATIC_PEERS"] = peer.address
    else:
        env["ROS_DISCOVERY_SERVER"] = f"{server.address}:{SERVER_PORT}"
    return env


def ctl(host: Host, env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    """pacman-ctl run on ``host``."""
    return subprocess.run(
        [*host.prefix(env), sys.executable, "-m", "pacman_ros.tools.ctl", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )


@contextmanager
def split_graph(mode: str, params: Path) -> Iterator[tuple[Host, dict[str, str]]]:
    """The graph over two hosts; yields the robot host and its environment (for pacman-ctl there)."""
    with two_hosts("g") as (robot, compute):
        robot_env, compute_env = host_env(mode, robot, compute, robot), host_env(mode, compute, robot, robot)
        started: list[Graph] = []
        server = None
        if mode == "discovery_server":  # first, as a user would: nodes started before it wait for it
            server = subprocess.Popen(
                [*robot.prefix(robot_env), sys.executable, "-m", "pacman_ros.tools.discovery_server"]
                + ["-i", "0", "-l", robot.address, "-p", str(SERVER_PORT)],
                stdout=subprocess.PIPE,
                text=True,
            )
            assert server.stdout is not None
            assert any("Server is running" in line for line in server.stdout), "the discovery server started"
        try:
            started.append(Graph(params, "--only", ROBOT_NODES, wrap=robot.prefix(robot_env)))
            started.append(Graph(params, "--only", COMPUTE_NODES, wrap=compute.prefix(compute_env)))
            yield robot, robot_env
        finally:
            for graph in started:
                graph.kill()
            if server is not None:
                server.kill()
                server.wait(timeout=10)


@pytest.mark.parametrize("mode", ["static_peers", "discovery_server"])
def test_a_graph_split_over_two_hosts_runs_episodes_and_serves_task_switches(
    mode: str, tmp_path: Path, committee: Path
) -> None:
    params = write_params(tmp_path / "graph.yaml", committee, task_id="vel_1.500")
    with split_graph(mode, params) as (robot, env):
        episodes = ctl(robot, env, "echo", "/pacman/episode", "--count", "2", "--timeout", "90")
        assert episodes.returncode == 0, episodes
        assert episodes.stdout.count("length: 200") == 2 and "member: 1" in episodes.stdout, episodes.stdout
        switched = ctl(robot, env, "task", "--id", "vel_0.450")
        assert switched.returncode == 0 and "member 0" in switched.stdout, switched
        actions = ctl(robot, env, "echo", "/pacman/action", "--count", "5", "--timeout", "30")
        assert actions.returncode == 0 and "member: 0" in actions.stdout, actions
