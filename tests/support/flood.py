"""A separate-process flood of /pacman/task descriptors at a fixed rate, for the load test.

Runs in its own process so that the test process (and its probe) does not compete with it for one GIL.
Every ``bad_every``-th descriptor is malformed (cycling through the kinds a misbehaving client sends); the
others are valid HalfCheetahVel targets cycling through ``targets``. The last descriptor sent is always
``final`` (valid), so the test knows which selection must stand after the flood. Prints one JSON line:
how many were sent, how many of them malformed, and the achieved rate.

    python -m tests.support.flood --rate 1000 --seconds 10 --targets 1.2 1.5 1.8 --final 1.6
"""

from __future__ import annotations

import argparse
import json
import math
import time

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node

from pacman_msgs.msg import TaskDescriptor
from pacman_ros.nodes.qos import TASK_TOPIC, TOPIC_QOS
from pacman_ros.nodes.ros_defaults import apply_ros_defaults
from pacman_ros.nodes.wire import stamp_now

MALFORMED: tuple[dict, ...] = (
    {"parameters": [math.nan]},
    {"parameters": [1.0, 2.0]},
    {"parameters": [math.inf]},
    {"parameters": [1e300]},
    {"task_id": "no_such_task"},
    {"description": "x" * 10_000},
    {},
)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=float, default=1000.0, help="descriptors per second")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--targets", type=float, nargs="+", default=[1.2, 1.5, 1.8])
    parser.add_argument("--final", type=float, default=1.6)
    parser.add_argument("--bad-every", type=int, default=5, help="every N-th descriptor is malformed (0: none)")
    args = parser.parse_args()

    apply_ros_defaults()
    rclpy.init()
    node = Node("pacman_test_flood")
    pub = node.create_publisher(TaskDescriptor, TASK_TOPIC, TOPIC_QOS[TASK_TOPIC])
    deadline = time.monotonic() + 30
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    period, sent, bad = 1.0 / args.rate, 0, 0
    start = time.monotonic()
    total = int(args.rate * args.seconds)
    for i in range(total):
        fields: dict
        if i == total - 1:
            fields = {"parameters": [args.final]}
        elif args.bad_every and i % args.bad_every == args.bad_every - 1:
            fields, bad = MALFORMED[(i // args.bad_every) % len(MALFORMED)], bad + 1
        else:
            fields = {"parameters": [args.targets[i % len(args.targets)]]}
        msg = TaskDescriptor(**fields)
        stamp_now(msg.header.stamp)
        pub.publish(msg)
        sent += 1
        pause = start + (i + 1) * period - time.monotonic()
        if pause > 0:
            time.sleep(pause)
    elapsed = time.monotonic() - start
    # the final descriptor must reach every reader before the writer goes away: a fixed 1 s was too short for a
    # selector still working through the flood on a loaded machine (a clean-clone run lost it)
    pub.wait_for_all_acked(Duration(seconds=20))
    print(json.dumps({"sent": sent, "malformed": bad, "rate": sent / elapsed}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
