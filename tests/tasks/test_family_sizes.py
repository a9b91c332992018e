"""Each family declares its simulator's sizes so that loading a member needs no simulator: they must be true.

The built-in families are listed from pacman-ros's own entry points, not from the registry: a plugin that another
test installs into the shared venv mid-run would otherwise change what a later pytest worker collects (pytest-xdist
refuses workers whose collections differ). Each example plugin's test checks its family with the same helper."""

from __future__ import annotations

import importlib.metadata

import pytest

from pacman_ros.sim.env import make_env
from pacman_ros.tasks.family import TaskFamily
from pacman_ros.tasks.metaworld_mt50 import default_phi3_path
from pacman_ros.tasks.registry import GROUP, get_family

BUILT_IN = sorted(ep.name for ep in importlib.metadata.distribution("pacman-ros").entry_points.select(group=GROUP))


def assert_declared_sizes(family: TaskFamily) -> None:
    """The family's obs_dim, action_dim and env_class are those of the environment it makes."""
    env = make_env(family, seed=0)
    try:
        assert (family.obs_dim, family.action_dim) == (env.observation_space.shape[0], env.action_space.shape[0])
        assert type(env).__module__ + ":" + type(env).__name__ == family.env_class
    finally:
        env.close()


@pytest.mark.parametrize("name", BUILT_IN)
def test_declared_sizes_are_the_environments(name: str) -> None:
    if name == "metaworld_mt50_phi3" and not default_phi3_path().is_file():
        pytest.skip(f"no {default_phi3_path()}")
    assert_declared_sizes(get_family(name))
