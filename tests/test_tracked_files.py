"""What git tracks: no file over 2 MB outside committees/, no trial weights or resume states at all, and nothing
that reads a folder beside the repository (a user's clone has nothing beside it)."""

from __future__ import annotations

import fnmatch
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).parents[1]
MAX_BYTES = 2 * 1024 * 1024
SHIPPED = "committees/"  # the shipped committees: the only weights in git
NEVER = ("experiments/runs/*/members/*", "*.resume.safetensors")  # trial weights and resume states
# The developers keep notes in a folder beside their checkout; a user has none: nothing tracked names it.
BESIDE_THE_REPO = re.compile(r"\.\./shared|[\"']shared[\"']\s*/|shared/(data|DESIGN)")
TEXT = (".py", ".sh", ".md", ".toml", ".cmake", ".txt", ".yaml", ".cfg", "Makefile", "run")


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


def test_nothing_reads_a_folder_beside_the_repository() -> None:
    found = []
    for path in _tracked():
        if path.endswith(TEXT) and not path.startswith(SHIPPED) and (REPO / path).is_file():
            text = (REPO / path).read_text(encoding="utf-8", errors="replace")
            found += [f"{path}:{n}" for n, line in enumerate(text.splitlines(), 1) if BESIDE_THE_REPO.search(line)]
    assert not found, f"paths beside the repository (ship the data in the package instead): {found}"
