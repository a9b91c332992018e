"""Each family declares its simulator's sizes so that loading a member needs no simulator: they must be true."""

from __future__ import annotations

import pytest

from pacman_ros.sim.env import make_env
from pacman_ros.tasks.metaworld_mt50 import default_phi3_path
from pacman_ros.tasks.registry import family_names, get_family


@pytest.mark.parametrize("name", family_names())
def test_declared_sizes_are_the_environments(name: str) -> None:
    if name == "metaworld_mt50_phi3" and not default_phi3_path().is_file():
        pytest.skip(f"no {default_phi3_path()}")
    family = get_family(name)
    env = make_env(family, seed=0)
    try:
        assert (family.obs_dim, family.action_dim) == (env.observation_space.shape[0], env.action_space.shape[0])
        assert type(env).__module__ + ":" + type(env).__name__ == family.env_class
    finally:
        env.close()
