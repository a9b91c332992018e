"""A graph whose policy nodes run their members on onnxruntime (backend: onnx) acts, reports the ONNX
file's sha256, and refuses a bad ONNX file set at run time with the reason while the old weights act."""

from __future__ import annotations

import shutil
from pathlib import Path

from harness.graph import Probe, serving_graph, wait_until, write_params
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.tools import export


def test_policy_nodes_with_the_onnx_backend_act(committee: Path, tmp_path: Path, probe: Probe) -> None:
    directory = tmp_path / "committee"
    shutil.copytree(committee, directory)
    assert export.main(["--onnx", str(directory)]) == 0
    manifest = load_manifest(directory)
    params = write_params(tmp_path / "graph.yaml", directory, policies={k: {"backend": "onnx"} for k in range(3)})
    mark = len(probe.statuses)  # the module's probe may hold statuses of earlier graphs
    with serving_graph(params, probe):
        status = probe.active_status("pacman_policy_1", after=mark)
        assert status["backend"] == "onnx" and status["sha256"] == manifest.members[1].onnx_sha256, status
        bad = directory / "members" / "broken.onnx"
        bad.write_bytes((directory / "members" / "member_1.onnx").read_bytes()[:500])
        result = probe.set_checkpoint(1, str(bad))
        assert not result.successful and str(bad) in result.reason, result.reason
        mark = len(probe.actions)
        wait_until(lambda: any(a.member == 1 for a in probe.actions[mark:]), 30, "actions after the refusal")
