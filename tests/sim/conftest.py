"""The sim's ROS-free tests: episodes on a real MuJoCo environment, a recorder where the node's publishers are."""

from __future__ import annotations

import numpy as np
import pytest

from pacman_ros.sim.env import make_env
from pacman_ros.sim.episodes import SimEpisodes
from pacman_ros.tasks.registry import get_family
from tests.sim.episode_recorder import Recorder


@pytest.fixture
def sim() -> tuple[SimEpisodes, Recorder]:
    family = get_family("halfcheetah_vel")
    recorder = Recorder()
    episodes = SimEpisodes(make_env(family, family.get_task("vel_1.000"), seed=0), recorder)
    recorder.episodes = episodes
    episodes.start_episode()
    episodes.take_selection(1, "vel_1.000", np.array([1.0]), sequence=1)
    recorder.events.clear()
    yield episodes, recorder
    episodes.env.close()
