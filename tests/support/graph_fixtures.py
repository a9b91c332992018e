"""Fixtures of the tests that run the graph (tests/graph, the load test in tests/reliability): a tiny
committee on disk (shared by the whole session) and one probe node in the test process per module.

The tests run the real nodes in separate processes (through pacman-launch) over real DDS; they
inherit ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST from tests/conftest.py.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from harness.graph import Probe
from harness.tiny_committee import build_committee


@pytest.fixture(scope="session")
def committee(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Three random-init members covering target velocities [0, 3] (epsilon 0.5 around 0.5, 1.5, 2.5)."""
    return build_committee(tmp_path_factory.mktemp("committee"))


@pytest.fixture(scope="session")
def gappy_committee(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same members with epsilon 0.25: velocities such as 1.0 or 2.9 are outside every ball."""
    return build_committee(tmp_path_factory.mktemp("gappy_committee"), epsilon=0.25)


@pytest.fixture(scope="module")
def probe() -> Iterator[Probe]:
    """One per module, not per session: a probe that watched one graph after another go hung in Fast DDS at the
    session's end (harness.graph.Probe.close). A module's graph fixture closes it before its graph stops."""
    p = Probe()
    yield p
    p.close()
