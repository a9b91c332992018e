"""docs/import.md as a newcomer follows it: a torch MLP exported with torch.onnx.export (not our exporter) and
one of the shipped checkpoints become a committee through pacman-import, and the launched graph acts with the
exported policy. Every block of the page runs in order from a scratch directory: files are written where their
first line says, commands run as shown, each in a process of its own (a tool that crashes fails the test with its
output, not the pytest worker); the pacman-launch line starts the graph, and the test waits for an action of the
imported member."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from harness.graph import REPO, Probe, serving_graph
from pacman_ros.committee.manifest import load_manifest

DOC = REPO / "docs" / "import.md"
BLOCK = re.compile(r"```(python|yaml|bash)\n(.*?)```", re.S)
SCRIPTS = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
LAUNCH = ".venv/bin/pacman-launch"
BIN = Path(sys.executable).parent


def run(line: str) -> None:
    """A line of the page, from the current directory, with this venv's interpreter or console command
    (pyproject.toml's [project.scripts])."""
    argv = shlex.split(line)
    head = argv[0].removeprefix(".venv/bin/")
    assert head == "python" or head in SCRIPTS, f"docs/import.md runs {argv[0]}, which pyproject.toml does not declare"
    done = subprocess.run([str(BIN / head), *argv[1:]], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"{line}: exit {done.returncode}\n{done.stdout}\n{done.stderr}"


def test_the_page_runs_to_an_acting_imported_member(
    tmp_path: Path, probe: Probe, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "committees").symlink_to(REPO / "committees")
    launched: list[Path] = []
    for kind, body in BLOCK.findall(DOC.read_text()):
        if kind != "bash":
            target = tmp_path / body.splitlines()[0].removeprefix("# ").strip()
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(body)
            continue
        for line in filter(None, (s.strip() for s in body.splitlines())):
            if line.startswith(LAUNCH):
                launched.append(tmp_path / shlex.split(line)[1])
                continue
            run(line)
    committee = tmp_path / "out" / "import" / "committee"
    manifest = load_manifest(committee)
    assert manifest.k == 2 and manifest.coverage == 1.0 and manifest.members[1].checkpoint is None
    assert all(member.onnx_sha256 for member in manifest.members)
    assert len(launched) == 1
    mark = len(probe.statuses)  # the module's probe may hold statuses of earlier graphs
    with serving_graph(launched[0], probe, member=1):
        status = probe.active_status("pacman_policy_1", after=mark)
        assert status["backend"] == "onnx" and status["sha256"] == manifest.members[1].onnx_sha256, status
