"""rl/allocator.py: a learner keeps freed pages mapped unless the user set glibc's own variables."""

from __future__ import annotations

import os
import platform
import subprocess
import sys

import pytest

pytestmark = pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="mallopt is glibc's")

# In a child: malloc's settings are process-wide, and the test's own process keeps its defaults.
PROBE = "from pacman_ros.rl.allocator import retain_freed_memory; print(retain_freed_memory())"


def _retained(**env: str) -> str:
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, env={**os.environ, **env})
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_both_thresholds_are_set_on_glibc() -> None:
    assert _retained() == "True"


@pytest.mark.parametrize("name", ["MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_"])
def test_a_users_malloc_variable_wins(name: str) -> None:
    assert _retained(**{name: "131072"}) == "False"
