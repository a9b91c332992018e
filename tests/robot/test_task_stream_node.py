"""pacman-task-stream over DDS: a joystick's noisy Twist stream back and forth across a ball's boundary of the tiny
committee (members at 0.5 and 1.5 m/s, epsilon 0.5: the balls meet at 1.0), linear.x as the target velocity.

The node is the graph's selector (one owner of /pacman/selection): every Twist becomes a selection whose parameters
are that message's, and the member switches once per crossing where the nearest member flips with the noise. It
runs in a namespace of its own, so no other test's graph hears its latched selection. A second node takes a
sensor_msgs/Joy axis through the mapping instead, in a namespace of its own too.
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
from sensor_msgs.msg import Joy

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


def start(namespace: str, committee: Path, log: Path, *args: str) -> subprocess.Popen[bytes]:
    """pacman-task-stream in ``namespace`` on the tiny committee, its output in ``log``; ``args``: -p KEY:=VALUE."""
    params = [arg for pair in args for arg in ("-p", pair)]
    with log.open("wb") as out:
        return subprocess.Popen(
            [sys.executable, "-m", "pacman_ros.nodes.task_stream", "--ros-args", "-r", f"__ns:={namespace}",
             "-p", f"committee:={committee}", *params],
            cwd=REPO, stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
        )  # fmt: skip


def stop(process: subprocess.Popen[bytes], log: Path) -> None:
    process.terminate()
    assert process.wait(timeout=20) == 0, log.read_text()[-3000:]


@pytest.fixture(scope="module")
def task_stream(committee: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    log = tmp_path_factory.mktemp("task_stream") / "task_stream.log"
    process = start(
        NS, committee, log, "task_source.params:=[linear.x]", f"hysteresis:={HYSTERESIS}", f"dwell_s:={DWELL_S}"
    )
    yield log
    stop(process, log)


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


JOY_NS = "/stream_joy"
JOY_AXES = [0.0, -1.0, -0.6, -0.2, 0.2, 0.6, 1.0]  # axis 1, the left stick's vertical, as joy_node sends it


def test_a_joystick_axis_mapped_to_the_target_velocity_selects_each_message_and_a_short_joy_is_refused(
    committee: Path, probe: Probe, tmp_path: Path
) -> None:
    """task_source.type: joy on its default topic ``joy``: axis 1 scaled and offset into 0..2 m/s (value = axis * 1
    + 1), clipped to 0.2..1.8. Each Joy becomes one selection with that value; with no hysteresis or dwell the
    member is the nearest representative's. A Joy without axis 1 is refused in one line naming the topic and the
    axis, and selects nothing."""
    log = tmp_path / "task_stream_joy.log"
    process = start(
        JOY_NS, committee, log, "task_source.type:=joy", "task_source.axes:=[1]", "task_source.scale:=1.0",
        "task_source.offset:=1.0", "task_source.lower:=0.2", "task_source.upper:=1.8", "hysteresis:=0.0",
        "dwell_s:=0.0",
    )  # fmt: skip
    selections: list[CommitteeSelection] = []
    probe.node.create_subscription(CommitteeSelection, f"{JOY_NS}/pacman/selection", selections.append, SELECTIONS)
    joy = probe.node.create_publisher(Joy, f"{JOY_NS}/joy", STREAM)
    try:
        wait_until(lambda: joy.get_subscription_count() > 0, 60, f"the node on joy\n{log.read_text()}")
        # The first message again until one is answered (the node's reader may match after the first went out).
        for _ in range(30):
            joy.publish(Joy(axes=[0.0, JOY_AXES[0], 0.0]))
            try:
                wait_until(lambda: selections and list(selections[-1].parameters) == [1.0], 2, "an answer")
                break
            except AssertionError:
                continue
        base = selections[-1].sequence
        for axis in JOY_AXES[1:]:
            joy.publish(Joy(axes=[0.0, axis, 0.0]))
        wait_until(lambda: selections[-1].sequence >= base + len(JOY_AXES) - 1, 30, "a selection per Joy")
        streamed = sorted((s for s in selections if s.sequence > base), key=lambda s: s.sequence)
        expected = [min(max(float(np.float32(axis)) + 1.0, 0.2), 1.8) for axis in JOY_AXES[1:]]  # Joy axes: float32
        assert [s.parameters[0] for s in streamed] == expected
        assert [s.member for s in streamed] == [int(abs(v - 1.5) < abs(v - 0.5)) for v in expected]
        heard = len(selections)
        joy.publish(Joy(axes=[0.3]))
        wait_until(lambda: "joy: the Joy has 1 axes, no axis 1" in log.read_text(), 30, "the refusal")
        refusals = [line for line in log.read_text().splitlines() if "refused task descriptor" in line]
        assert len(refusals) == 1 and f"{JOY_NS}/joy: the Joy has 1 axes, no axis 1" in refusals[0], refusals
        assert len(selections) == heard, "a selection from a Joy without the mapped axis"
    finally:
        probe.node.destroy_publisher(joy)
        stop(process, log)
