"""Run inside a test host (``python -m harness.net_probe SECONDS``): record the graph as that host
sees it for SECONDS, then print one JSON object. The network tests and bench/bench_network.py read it.

Recorded with the wall clock (one machine, so every host shares it): the sim's status reports, the
arrival of every observation and action, and the selections.
"""

from __future__ import annotations

import json
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from pacman_msgs.msg import Action, CommitteeSelection, Observation
from pacman_ros.nodes.qos import ACTION_TOPIC, DIAGNOSTICS_TOPIC, OBSERVATION_TOPIC, SELECTION_TOPIC, TOPIC_QOS


def main() -> int:
    seconds = float(sys.argv[1])
    rclpy.init()
    node = Node("pacman_net_probe")
    record: dict[str, list] = {"sim": [], "observations": [], "actions": [], "selections": []}

    def on_status(array: DiagnosticArray) -> None:
        for status in array.status:
            if status.name == "pacman_sim":
                record["sim"].append([time.time(), {kv.key: kv.value for kv in status.values}])

    node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_status, TOPIC_QOS[DIAGNOSTICS_TOPIC])
    node.create_subscription(
        Observation,
        OBSERVATION_TOPIC,
        lambda o: record["observations"].append([time.time(), o.episode, o.step]),
        TOPIC_QOS[OBSERVATION_TOPIC],
    )
    node.create_subscription(
        Action,
        ACTION_TOPIC,
        lambda a: record["actions"].append([time.time(), a.member, a.episode, a.step]),
        TOPIC_QOS[ACTION_TOPIC],
    )
    node.create_subscription(
        CommitteeSelection,
        SELECTION_TOPIC,
        lambda s: record["selections"].append([time.time(), s.sequence, s.member]),
        TOPIC_QOS[SELECTION_TOPIC],
    )
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    print(json.dumps(record))
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
