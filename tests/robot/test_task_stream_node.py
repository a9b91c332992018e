"""pacman-task-stream over DDS: a joystick's noisy Twist stream back and forth across a ball's boundary of the tiny
committee (members at 0.5 and 1.5 m/s, epsilon 0.5: the balls meet at 1.0), linear.x as the target velocity.

The node is the graph's selector (one owner of /pacman/selection): every Twist becomes a selection whose parameters
are that message's, and the member switches once per crossing where the nearest member flips with the noise. It
runs in a namespace of its own, so no other test's graph hears its latched selection.
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from geometry_msgs.msg import Twist
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from harness.graph import REPO, Probe, wait_until
from pacman_msgs.msg import CommitteeSelection

NS = "/stream"
RATE = 50.0  # messages per second, as a joystick driver sends them
SECONDS = 8.0
HYSTERESIS, DWELL_S = 0.1, 0.3
WARM_UP = 0.25  # m/s, member 0's: sent until the node answers, before the stream
# Every selection the node makes, however the test process lags (the node's writer keeps one: latched).
SELECTIONS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10_000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)


def stream(seed: int = 11) -> list[float]:
    """A target from 0.7 back and forth across 1.0 (at 1, 3, 5 and 7 s), with a joystick's noise."""
    rng = np.random.default_rng(seed)
    times = np.arange(0.0, SECONDS, 1.0 / RATE)
    return [float(1.0 - 0.3 * math.cos(2 * math.pi * t / 4.0) + rng.normal(0.0, 0.05)) for t in times]


@pytest.fixture(scope="module")
def task_stream(committee: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    log = tmp_path_factory.mktemp("task_stream") / "task_stream.log"
    with log.open("wb") as out:
        process = subprocess.Popen(
            [sys.executable, "-m", "pacman_ros.nodes.task_stream", "--ros-args", "-r", f"__ns:={NS}",
             "-p", f"committee:={committee}", "-p", "task_source.params:=[linear.x]",
             "-p", f"hysteresis:={HYSTERESIS}", "-p", f"dwell_s:={DWELL_S}"],
            cwd=REPO, stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
        )  # fmt: skip
    yield log
    process.terminate()
    assert process.wait(timeout=20) == 0, log.read_text()[-3000:]


def first_answer(cmd_vel: Any, selections: list[CommitteeSelection]) -> int:
    """The sequence of the selection answering a first message (sent again until one is answered: the first may go
    before the node's reader has matched), after which the stream starts."""
    warm_up = Twist()
    warm_up.linear.x = WARM_UP
    for _ in range(30):
        cmd_vel.publish(warm_up)
        try:
            return int(wait_until(lambda: selections and selections[-1].sequence, 2, "an answer"))
        except AssertionError:
            continue
    raise AssertionError("the node answered none of 30 messages")


def test_a_noisy_twist_stream_switches_once_per_crossing_and_the_task_follows_every_message(
    task_stream: Path, probe: Probe
) -> None:
    selections: list[CommitteeSelection] = []
    probe.node.create_subscription(CommitteeSelection, f"{NS}/pacman/selection", selections.append, SELECTIONS)
    cmd_vel = probe.node.create_publisher(Twist, f"{NS}/cmd_vel", STREAM)
    wait_until(lambda: cmd_vel.get_subscription_count() > 0, 60, f"the node on cmd_vel\n{task_stream.read_text()}")

    base = first_answer(cmd_vel, selections)
    values = stream()
    start = time.monotonic()
    for i, vx in enumerate(values):  # at 50 Hz of this process's clock
        time.sleep(max(start + i / RATE - time.monotonic(), 0.0))
        msg = Twist()
        msg.linear.x = vx
        cmd_vel.publish(msg)
    last = wait_until(
        lambda: next((s for s in selections[::-1] if list(s.parameters) == [values[-1]]), None),
        30,
        f"the last message's selection ({len(values)} sent; the last heard {selections[-1]})",
    )
    streamed = sorted((s for s in selections if s.sequence > base), key=lambda s: s.sequence)
    # Every message was one selection (the sequence grows by one each), its parameters the message's.
    assert last.sequence == base + len(values) and streamed[-1] is last
    assert all(list(s.parameters) == [values[s.sequence - base - 1]] for s in streamed)
    members = [s.member for s in streamed]
    nearest = [int(abs(vx - 1.5) < abs(vx - 0.5)) for vx in values]  # the plain selector's choice (member 1: 1.5)
    assert sum(a != b for a, b in zip(nearest, nearest[1:])) > 10  # the noise flips the nearest member
    assert sum(a != b for a, b in zip(members, members[1:])) == 4, members  # one switch per crossing
    assert task_stream.read_text().count("selection ") <= 5 + 1, "only switches are logged"
