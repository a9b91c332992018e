"""pacman-record --out RUN.mcap [--topics ...] [--seconds N] [--namespace NS]: the graph's topics to MCAP.

The file follows rosbag2's MCAP layout: profile "ros2", one channel per topic with message encoding
"cdr" (the bytes as DDS delivered them: the subscriptions are raw, nothing is re-serialized) and the
publishers' QoS as its "offered_qos_profiles" metadata, and one "ros2msg" schema per type holding its full
message definition, so `ros2 bag info`, Foxglove and
PlotJuggler open it. Each topic is subscribed with the QoS it is published with (nodes/qos.py); names
are relative and resolve in --namespace, as pacman-ctl's do. The file is written beside RUN.mcap and
renamed once the writer is closed, which happens on --seconds, Ctrl-C or SIGTERM: RUN.mcap is always a
complete, readable file.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path
from types import FrameType

import yaml
from mcap.writer import Writer
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.qos import HistoryPolicy, QoSProfile

from pacman_ros.nodes.qos import TOPIC_QOS, graph_topic
from pacman_ros.tools.args import positive_seconds
from pacman_ros.tools.ctl import KNOWN_TYPES, Session, namespace_arg
from pacman_ros.tools.msg_definition import full_definition

PROFILE = "ros2"
READY = "recording"  # the line printed once every subscription exists (pacman-demo waits for it)
FIRST = "first message on"  # printed with the topic at its first message: the recorder has matched its writer


RECORD_DEPTH = 10_000  # samples a subscription holds for the recorder when it falls behind (a burst, a busy CPU)


def recording_qos(profile: QoSProfile) -> QoSProfile:
    """A topic's profile (its reliability and durability, so it matches the publishers) with a deep reader
    history: a depth-10 reader drops samples of a burst that arrive before the recorder's callback takes them."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=RECORD_DEPTH,
        reliability=profile.reliability,
        durability=profile.durability,
    )


def offered_qos_profiles(profile: QoSProfile) -> str:
    """A channel's "offered_qos_profiles" metadata as rosbag2 (Jazzy, bag version 9) writes it: a YAML list
    of the publishers' profiles, policies by name. `ros2 bag play` offers these again, so a latched topic
    replays latched; without them it falls back to reliable, volatile."""

    def duration(d: Duration) -> dict[str, int]:
        sec, nsec = divmod(d.nanoseconds, 1_000_000_000)
        return {"sec": sec, "nsec": nsec}

    return yaml.safe_dump(
        [
            {
                "history": profile.history.name.lower(),
                "depth": profile.depth,
                "reliability": profile.reliability.name.lower(),
                "durability": profile.durability.name.lower(),
                "deadline": duration(profile.deadline),
                "lifespan": duration(profile.lifespan),
                "liveliness": profile.liveliness.name.lower(),
                "liveliness_lease_duration": duration(profile.liveliness_lease_duration),
                "avoid_ros_namespace_conventions": profile.avoid_ros_namespace_conventions,
            }
        ],
        sort_keys=False,
    )


def type_name(msg_type: type) -> str:
    """ "pkg/msg/Name" of a generated message class."""
    return f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"


def record(
    out: Path, topics: list[str], namespace: str = "", seconds: float | None = None, log: Callable[[str], None] = print
) -> dict[str, int]:
    """Record ``topics`` (graph names) until ``seconds`` pass or the process is interrupted; count per topic."""
    partial = out.with_name(f".{out.name}.{os.getpid()}.part")
    session = Session(namespace)
    counts: dict[str, int] = {}
    stream = open(partial, "wb")
    writer = Writer(stream)
    writer.start(profile=PROFILE, library="pacman-record")
    try:
        schemas: dict[type, int] = {}
        for topic in topics:
            msg_type = KNOWN_TYPES[topic]
            if msg_type not in schemas:
                schemas[msg_type] = writer.register_schema(
                    type_name(msg_type), "ros2msg", full_definition(type_name(msg_type)).encode()
                )
            name = session.node.resolve_topic_name(topic)
            offered = {"offered_qos_profiles": offered_qos_profiles(TOPIC_QOS[topic])}
            channel = writer.register_channel(name, "cdr", schemas[msg_type], metadata=offered)
            counts[name] = 0

            def on_message(data: bytes, channel: int = channel, name: str = name) -> None:
                now = time.time_ns()
                writer.add_message(channel, log_time=now, data=data, publish_time=now, sequence=counts[name])
                if not counts[name]:
                    log(f"{FIRST} {name}")
                counts[name] += 1

            session.node.create_subscription(msg_type, topic, on_message, recording_qos(TOPIC_QOS[topic]), raw=True)
        log(f"{READY} {', '.join(counts)} to {out}")
        deadline = float("inf") if seconds is None else time.monotonic() + seconds
        session.spin_until(lambda: time.monotonic() >= deadline, deadline - time.monotonic())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        writer.finish()
        stream.close()
        os.replace(partial, out)
        session.close()
    return counts


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="pacman-record", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True, type=Path, help="the MCAP file to write (RUN.mcap)")
    p.add_argument(
        "--topics",
        nargs="+",
        default=list(TOPIC_QOS),
        help=f"graph topics to record, relative or absolute (default: all of {', '.join(TOPIC_QOS)})",
    )
    p.add_argument(
        "--seconds", type=positive_seconds, default=None, help="stop after this long (default: until Ctrl-C)"
    )
    p.add_argument(
        "--namespace",
        default="",
        type=namespace_arg,
        help="the graph's ROS namespace (as given to pacman-launch --namespace); default: the root namespace",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    topics = []
    for topic in args.topics:
        known = graph_topic(topic, args.namespace)
        if known is None:
            print(
                f"pacman-record: {topic} is not a graph topic: expected one of {', '.join(TOPIC_QOS)}", file=sys.stderr
            )
            return 2
        topics.append(known)
    if not args.out.parent.is_dir():
        print(f"pacman-record: {args.out.parent} is not a directory", file=sys.stderr)
        return 2

    def on_term(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_term)
    counts = record(
        args.out, topics, args.namespace, args.seconds, lambda text: print(text, file=sys.stderr, flush=True)
    )
    print(f"wrote {args.out}: " + ", ".join(f"{name} {n}" for name, n in counts.items()), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
