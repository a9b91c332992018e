"""Every pacman_msgs message crosses real DDS (rmw_fastrtps_cpp) between two processes intact."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from rclpy.node import Node
from std_msgs.msg import Header

from pacman_msgs.msg import Action, CommitteeSelection, EpisodeResult, Observation, TaskDescriptor

ECHO = Path(__file__).parents[1] / "harness" / "echo_node.py"


def header(sec: int) -> Header:
    h = Header(frame_id="")
    h.stamp.sec, h.stamp.nanosec = sec, 123_456_789
    return h


SAMPLES = [
    TaskDescriptor(
        header=header(1),
        task_id="vel_1.250",
        family="halfcheetah_vel",
        parameters=[1.25],
        description="run forward at 1.25 m/s",
    ),
    CommitteeSelection(
        header=header(2),
        task_id="vel_1.250",
        member=2,
        member_name="member_2",
        distance=0.0625,
        covered=True,
        parameters=[1.25],
        sequence=2**40 + 7,
    ),
    Observation(
        header=header(3),
        episode=4,
        step=199,
        observation=[0.5, -1.5, 3.0e-9, 1.0e12],
        reward=-0.75,
        terminated=False,
        truncated=True,
        success=True,
    ),
    Action(header=header(4), episode=4, step=198, member=1, action=[-1.0, 0.0, 0.25, 1.0, -0.5, 0.125]),
    EpisodeResult(episode=7, task_id="drawer-open-v3", member=0, episode_return=-123.5, success=True, length=500),
]


def field_values(message: object) -> dict[str, object]:
    """Every field of a message, nested messages flattened to their own field dicts."""
    values = {}
    for name in message.get_fields_and_field_types():
        value = getattr(message, name)
        if hasattr(value, "get_fields_and_field_types"):
            value = field_values(value)
        elif not isinstance(value, (str, bool, int, float)):
            value = list(value)
        values[name] = value
    return values


@pytest.fixture
def echo_process():
    process = subprocess.Popen([sys.executable, str(ECHO)], stdout=subprocess.PIPE, text=True)
    assert process.stdout is not None and process.stdout.readline().strip() == "ready"
    yield process
    process.terminate()
    assert process.wait(timeout=10) == 0


def test_every_message_round_trips_between_processes(echo_process: subprocess.Popen) -> None:
    rclpy.init()
    try:
        node = Node("pacman_test_msgs")
        assert rclpy.get_rmw_implementation_identifier() == "rmw_fastrtps_cpp"
        received: dict[str, object] = {}
        publishers = {}
        for sample in SAMPLES:
            name = type(sample).__name__
            publishers[name] = node.create_publisher(type(sample), f"/pacman_test/{name}/in", 10)
            node.create_subscription(
                type(sample), f"/pacman_test/{name}/out", lambda m, n=name: received.__setitem__(n, m), 10
            )
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not all(
            p.get_subscription_count() and node.count_publishers(f"/pacman_test/{n}/out") for n, p in publishers.items()
        ):
            rclpy.spin_once(node, timeout_sec=0.05)
        # Sent again every half second until it comes back: the graph shows the echo's publishers before its
        # writers have matched this reader, and a volatile sample published into that gap is gone (seen under load).
        resend_at = 0.0
        while time.monotonic() < deadline and len(received) < len(SAMPLES):
            if time.monotonic() >= resend_at:
                for sample in SAMPLES:
                    if type(sample).__name__ not in received:
                        publishers[type(sample).__name__].publish(sample)
                resend_at = time.monotonic() + 0.5
            rclpy.spin_once(node, timeout_sec=0.05)
        for sample in SAMPLES:
            name = type(sample).__name__
            assert name in received, f"{name} did not come back within the deadline"
            assert field_values(received[name]) == field_values(sample), name
        node.destroy_node()
    finally:
        rclpy.shutdown()
