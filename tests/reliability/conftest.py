"""Shared set-up of the reliability suite: hypothesis profiles, the task families, a guard on the text model.

Profiles: "reliability-ci" (the default, sized so the suite stays well under a minute on 2 cores) and
"reliability-deep" (many more examples, for a manual hunt:
``PACMAN_HYPOTHESIS_PROFILE=reliability-deep .venv/bin/python -m pytest tests/reliability``). Tests take
the chosen one as ``settings.get_profile("reliability")``; nothing is loaded globally, so other test
directories keep hypothesis' own defaults. Examples are derandomized, so a failure reproduces run to run.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

from pacman_ros.sim.env import TaskEnv, make_env
from pacman_ros.tasks import embedding
from pacman_ros.tasks.family import TaskFamily
from pacman_ros.tasks.metaworld_mt50 import default_phi3_path
from pacman_ros.tasks.registry import get_family

_COMMON = dict(
    deadline=None,  # a shared 2-core machine: timing is noise, the outcome is what is asserted
    derandomize=True,
    database=None,  # nothing written into the working tree
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
settings.register_profile("reliability-ci", max_examples=25, **_COMMON)
settings.register_profile("reliability-deep", max_examples=1000, **_COMMON)
settings.register_profile(
    "reliability", parent=settings.get_profile(os.environ.get("PACMAN_HYPOTHESIS_PROFILE", "reliability-ci"))
)

# Every family a descriptor can name; the Phi-3 one only where its released embeddings are on disk.
FAMILY_NAMES = [
    "halfcheetah_vel",
    "humanoid_dir",
    "metaworld_mt50",
    pytest.param(
        "metaworld_mt50_phi3",
        marks=pytest.mark.skipif(
            not default_phi3_path().is_file(), reason=f"official embeddings not found at {default_phi3_path()}"
        ),
    ),
]
SIM_FAMILY_NAMES = ["halfcheetah_vel", "humanoid_dir", "metaworld_mt50"]  # one simulator each


class TextModelReached(AssertionError):
    """Raised instead of loading the text model: a bad descriptor must be refused before any embedding."""


@pytest.fixture(params=FAMILY_NAMES)
def family(request: pytest.FixtureRequest) -> TaskFamily:
    return get_family(request.param)


@pytest.fixture(scope="module", params=SIM_FAMILY_NAMES)
def sim_family_name(request: pytest.FixtureRequest) -> str:
    """Module-scoped, so that a module can share one live env per family between its tests."""
    return request.param


def _start_episode(family: str, seed: int, steps: int) -> TaskEnv:
    env = make_env(family, seed=seed)
    env.reset()
    for _ in range(steps):
        env.step(np.zeros(env.action_space.shape))
    return env


@pytest.fixture(scope="session")
def start_episode() -> Callable[[str, int, int], TaskEnv]:
    """``start_episode(family, seed, steps)``: a new env that many zero-action steps into its first episode."""
    return _start_episode


@pytest.fixture()
def no_text_model(monkeypatch: pytest.MonkeyPatch) -> None:
    """Any attempt to load the MiniLM model fails the test (and keeps the suite fast)."""

    def refuse(self: embedding.TextEmbedder) -> None:
        raise TextModelReached("the text model was asked to embed a descriptor that should have been refused first")

    monkeypatch.setattr(embedding.TextEmbedder, "_load", refuse)


@pytest.fixture()
def marker(tmp_path: Path) -> Path:
    """A path that a code-execution payload would create; the tests prove it never appears."""
    return tmp_path / "payload-ran"


class Payload:
    """Unpickling this calls os.mkdir(path): proof that a loader ran code taken from a file.

    The pickle names only os.mkdir and the path (see __reduce__), so it unpickles anywhere.
    """

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self) -> tuple:
        return (os.mkdir, (self.path,))


@pytest.fixture()
def payload() -> type[Payload]:
    """The payload class: ``payload(marker)`` is an object whose unpickling creates ``marker``."""
    return Payload
