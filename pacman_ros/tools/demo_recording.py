"""pacman-demo's reading of its recording (run.mcap): each run's velocities and acting members, step by step."""

from __future__ import annotations

from pathlib import Path

from pacman_ros.nodes.qos import ACTION_TOPIC, OBSERVATION_TOPIC
from pacman_ros.tools.demo_tasks import TaskRun

VELOCITY_INDEX = 8  # HalfCheetah-v5 observation: qpos[1:] (8 values), then qvel; qvel[0] is forward velocity


def read_recording(path: Path, runs: list[TaskRun]) -> None:
    """Each run's velocity per step and the member whose action led to that state, from the recording."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    from pacman_msgs.msg import Action, Observation

    velocity: dict[tuple[int, int], float] = {}
    acted: dict[tuple[int, int], int] = {}
    with open(path, "rb") as f:
        topics = ["/" + OBSERVATION_TOPIC, "/" + ACTION_TOPIC]  # the demo's graph runs in the root namespace
        for _, channel, message in make_reader(f).iter_messages(topics=topics):
            if channel.topic == topics[0]:
                obs = deserialize_message(message.data, Observation)
                velocity[(obs.episode, obs.step)] = float(obs.observation[VELOCITY_INDEX])
            else:
                action = deserialize_message(message.data, Action)
                acted[(action.episode, action.step)] = action.member
    for run in runs:
        steps = sorted(s for e, s in velocity if e == run.episode and s > 0)
        run.velocities = [velocity[(run.episode, s)] for s in steps]
        run.members = [acted.get((run.episode, s - 1), run.member) for s in steps]
