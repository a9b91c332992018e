"""pacman-record in a namespace, read back with the mcap library alone (mcap-ros2-support decodes each message
from the schema in the file): the rosbag2 layout, every topic, every message, their contents; Ctrl-C leaves a
complete file."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from sensor_msgs.msg import JointState

from harness.graph import REPO, wait_until
from pacman_msgs.msg import EpisodeResult, GrowRequest, TaskDescriptor
from pacman_ros.nodes.qos import (
    DIAGNOSTICS_TOPIC,
    EPISODE_TOPIC,
    GROW_TOPIC,
    JOINT_STATES_TOPIC,
    TASK_TOPIC,
    TOPIC_QOS,
    resolved_topic,
)

NAMESPACE = f"/rec{os.getpid()}"
ACKED = Duration(seconds=10)  # a reliable sample acknowledged by every matched reader (the recorder)


def publish_acked(publisher: Publisher, messages: list, depth: int) -> None:
    """Publish in batches of the writer's history depth, each acknowledged by every reader before the next.

    A recorder that matched late on a loaded machine otherwise got only the last 10 of 25 episode results (the
    writer keeps `depth`). Not once per message: each wait lasts until the writer's next heartbeat, about 3 s,
    and 35 of them made this test take 107 s.
    """
    for start in range(0, len(messages), depth):
        for message in messages[start : start + depth]:
            publisher.publish(message)
        assert publisher.wait_for_all_acked(ACKED), f"{publisher.topic_name}: messages from {start} not acknowledged"


def test_a_recording_reads_back_with_the_mcap_library(tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    recorder = subprocess.Popen(
        [sys.executable, "-m", "pacman_ros.tools.record", "--out", str(out), "--namespace", NAMESPACE],
        cwd=REPO,
        stderr=subprocess.PIPE,
        text=True,
    )
    context = Context()
    rclpy.init(context=context)
    node = Node("recording_source", namespace=NAMESPACE, context=context)
    try:
        publishers = {
            topic: node.create_publisher(msg_type, topic, TOPIC_QOS[topic])
            for topic, msg_type in (
                (TASK_TOPIC, TaskDescriptor),
                (EPISODE_TOPIC, EpisodeResult),
                (JOINT_STATES_TOPIC, JointState),
                (DIAGNOSTICS_TOPIC, DiagnosticArray),
                (GROW_TOPIC, GrowRequest),
            )
        }
        wait_until(lambda: all(p.get_subscription_count() for p in publishers.values()), 30, "the recorder")
        time.sleep(0.5)  # the writer has matched the reader; give the reader's side of the match time too
        publishers[TASK_TOPIC].publish(TaskDescriptor(task_id="vel_1.500", parameters=[1.5]))
        for state in ("asked", "training", "added"):  # a committee's growth, as the selector publishes it
            publishers[GROW_TOPIC].publish(GrowRequest(id="grow_1", task_id="vel_3.000", state=state, member=3))
        publish_acked(
            publishers[EPISODE_TOPIC],
            [EpisodeResult(task_id=f"t{i}", member=i % 3, episode_return=i * 0.5) for i in range(25)],
            TOPIC_QOS[EPISODE_TOPIC].depth,
        )
        publish_acked(
            publishers[JOINT_STATES_TOPIC],
            [JointState(name=["a", "b"], position=[float(i), -float(i)]) for i in range(10)],
            TOPIC_QOS[JOINT_STATES_TOPIC].depth,
        )
        status = DiagnosticStatus(name="pacman_sim", message="ok", values=[KeyValue(key="steps", value="7")])
        for _ in range(5):
            publishers[DIAGNOSTICS_TOPIC].publish(DiagnosticArray(status=[status]))
        time.sleep(1.0)  # reliable delivery of the last samples
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        recorder.send_signal(signal.SIGINT)
        try:
            _, err = recorder.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            recorder.kill()  # a recorder that did not stop must not outlive the test
            recorder.communicate()
            raise
    assert recorder.returncode == 0, err
    assert not list(tmp_path.glob(".*.part")), "the partial file is renamed"

    with open(out, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header, summary = reader.get_header(), reader.get_summary()
        assert header.profile == "ros2" and summary is not None
        channels = {c.topic: c for c in summary.channels.values()}
        assert set(channels) >= {resolved_topic(t, NAMESPACE) for t in TOPIC_QOS}
        assert all(c.message_encoding == "cdr" for c in channels.values())
        assert all(s.encoding == "ros2msg" for s in summary.schemas.values())
        for topic, profile in TOPIC_QOS.items():  # the publishers' QoS, as ros2 bag play offers it again
            (offered,) = yaml.safe_load(channels[resolved_topic(topic, NAMESPACE)].metadata["offered_qos_profiles"])
            assert (offered["reliability"], offered["durability"], offered["depth"]) == (
                profile.reliability.name.lower(),
                profile.durability.name.lower(),
                profile.depth,
            ), topic
        got: dict[str, list] = {}
        for _, channel, _, decoded in reader.iter_decoded_messages():
            got.setdefault(channel.topic.removeprefix(NAMESPACE + "/"), []).append(decoded)
    assert [m.task_id for m in got[TASK_TOPIC]] == ["vel_1.500"] and list(got[TASK_TOPIC][0].parameters) == [1.5]
    assert [(m.task_id, m.member, m.episode_return) for m in got[EPISODE_TOPIC]] == [
        (f"t{i}", i % 3, i * 0.5) for i in range(25)
    ]
    assert [(m.id, m.state) for m in got[GROW_TOPIC]] == [("grow_1", s) for s in ("asked", "training", "added")]
    assert [list(m.position) for m in got[JOINT_STATES_TOPIC]] == [[float(i), -float(i)] for i in range(10)]
    statuses = [m.status[0] for m in got[DIAGNOSTICS_TOPIC]]
    assert len(statuses) == 5 and all(s.name == "pacman_sim" and s.values[0].value == "7" for s in statuses)
