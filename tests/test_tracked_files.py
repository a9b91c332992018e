"""What git tracks: no file over 2 MB outside committees/, and no trial weights or resume states at all."""

from __future__ import annotations

import fnmatch
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).parents[1]
MAX_BYTES = 2 * 1024 * 1024
SHIPPED = "committees/"  # the shipped committees: the only weights in git
NEVER = ("experiments/runs/*/members/*", "*.resume.safetensors")  # trial weights and resume states


def _tracked() -> list[str]:
    if shutil.which("git") is None or not (REPO / ".git").exists():
        pytest.skip("not a git checkout")
    out = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True, timeout=60).stdout
    return [p for p in out.decode().split("\0") if p]


def test_no_tracked_file_over_2_mb_outside_committees() -> None:
    big = {}
    for path in _tracked():
        file = REPO / path
        if not path.startswith(SHIPPED) and file.is_file() and (size := file.stat().st_size) > MAX_BYTES:
            big[path] = size
    assert not big, f"tracked files over {MAX_BYTES} bytes (keep them out of git): {big}"


def test_no_trial_weights_or_resume_state_is_tracked() -> None:
    found = [p for p in _tracked() if any(fnmatch.fnmatch(p, pattern) for pattern in NEVER)]
    assert not found, f"{len(found)} trial weight or resume files are tracked, e.g. {found[:3]}"
