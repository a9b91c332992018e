"""The grow worker end to end, as the grow node runs it: a subprocess on a tiny committee with a gap at 1.5 m/s
(real torch, real MuJoCo, a few hundred steps). Its stdout is JSON lines only; a kill leaves the committee loadable
and a rerun resumes; the gate adds the candidate as member K or refuses it with both scores; bad input exits 2."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from harness.tiny_committee import build_committee
from pacman_ros.committee.directory import checkpoint_path
from pacman_ros.committee.growth import GrowthError
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.policy.checkpoint import read_training_tensors
from pacman_ros.rl.grow import PROGRESS_NAME, Progress, start_progress
from pacman_ros.tasks.family import Task

TIMEOUT_S = 120


@pytest.fixture(scope="module")
def template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two random-init members with training state at 0.5 and 2.5 m/s, epsilon 0.5: 1.5 m/s lies outside both."""
    directory = tmp_path_factory.mktemp("grow") / "committee"
    return build_committee(directory, (0.5, 2.5), 0.5, hidden=(32, 32), training_state=True)


@pytest.fixture()
def committee(template: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(template, tmp_path / "committee"))


def command(committee: Path, *flags: str, request: str = "r1") -> list[str]:
    return [sys.executable, "-m", "pacman_ros.tools.grow_worker", "--committee", str(committee),
            "--request-id", request, "--threads", "1", *flags]  # fmt: skip


def run(committee: Path, *flags: str) -> tuple[int, list[dict[str, Any]], str]:
    """The worker's exit code, its events (every stdout line must be one JSON object) and its stderr."""
    done = subprocess.run(
        command(committee, *flags), cwd=committee.parent, capture_output=True, text=True, timeout=TIMEOUT_S
    )
    return done.returncode, [json.loads(line) for line in done.stdout.splitlines()], done.stderr


def files(directory: Path) -> dict[str, bytes]:
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


GROW = ("--params", "1.5", "--steps", "400", "--save-every", "100", "--episodes", "2", "--margin=-1e9")


def test_a_killed_worker_leaves_the_committee_loadable_and_a_rerun_resumes_and_adds(committee: Path) -> None:
    proc = subprocess.Popen(
        command(committee, *GROW), cwd=committee.parent, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
    )
    assert proc.stdout is not None
    first = []
    try:
        for line in proc.stdout:
            first.append(json.loads(line))
            if first[-1]["event"] == "progress":
                break
    finally:
        proc.kill()
        proc.wait(timeout=TIMEOUT_S)
        proc.stdout.close()
    assert first == [
        {"event": "start", "request": "r1", "task_id": "vel_1.500", "params": [1.5], "nearest": 0, "steps": 400,
         "resumed_from": 0},
        {"event": "progress", "steps": 100, "of": 400},
    ]  # fmt: skip
    assert load_manifest(committee).k == 2  # the SIGKILL left the committee as it was
    saved = json.loads((committee / "growth" / "r1" / PROGRESS_NAME).read_text())
    assert saved["steps"] >= 100 and saved["total"] == 400

    code, events, err = run(committee, *GROW)
    assert code == 0, err
    start, *progress, gate, added = events
    assert start["event"] == "start" and start["resumed_from"] == saved["steps"] > 0
    assert progress == [{"event": "progress", "steps": s, "of": 400} for s in range(saved["steps"] + 100, 401, 100)]
    assert gate["event"] == "gate" and gate["passed"] is True and gate["episodes"] == 2
    assert gate["seeds"] == [10_000, 10_001] and gate["margin"] == -1e9
    assert all(isinstance(gate[key], float) for key in ("candidate", "incumbent"))
    assert added == {"event": "added", "member": 2}
    grown = load_manifest(committee, verify_files=True)
    member = grown.members[2]
    assert grown.k == 3 and (member.grown_from, member.grow_request) == (0, "r1")
    assert member.representative.tolist() == [1.5] and "vel_1.500" in member.tasks
    assert grown.select(np.array([1.5])).member == 2  # the task is served by its own member now
    meta, tensors, _ = read_training_tensors(checkpoint_path(committee, member))  # the critics came along
    assert "train.log_alpha" in tensors and meta.steps == 400  # random-init members start at 0 steps
    assert not (committee / "growth").exists()  # the staging is cleared

    code, again, err = run(committee, *GROW)  # a rerun of an added request (a run killed after adding) says so
    assert code == 0, err
    assert [e["event"] for e in again] == ["start", "added"] and again[-1]["member"] == 2
    assert load_manifest(committee).k == 3


def test_a_huge_margin_refuses_with_both_scores_and_leaves_the_committee_unchanged(committee: Path) -> None:
    before = files(committee)
    code, events, err = run(committee, "--task-id", "vel_1.500", "--steps", "200", "--episodes", "1", "--margin", "1e9")
    assert code == 0, err
    gate, refused = events[-2:]
    assert gate["event"] == "gate" and gate["passed"] is False and gate["margin"] == 1e9
    assert refused["event"] == "refused"
    assert f"{gate['candidate']:.6g}" in refused["reason"] and f"{gate['incumbent']:.6g}" in refused["reason"]
    assert "\n" not in refused["reason"]
    assert files(committee) == before


@pytest.mark.parametrize(
    ("case", "flags", "expected"),
    [
        ("outside the family", ("--params", "5.0"), "must lie in [0.0, 3.0]"),
        ("unknown task", ("--task-id", "run_fast"), "unknown task id 'run_fast'"),
        ("no steps", ("--params", "1.5", "--steps", "0"), "argument --steps: expected an integer >= 1"),
        ("damaged member", ("--params", "1.5"), "the file changed after the manifest was written"),
        ("read-only", ("--params", "1.5"), "the committee directory is read-only"),
        ("bad request id", ("--params", "1.5", "--request-id", "../up"), "request id '../up'"),
    ],
)
def test_bad_input_is_one_line_an_error_event_and_exit_2_and_writes_nothing(
    committee: Path, case: str, flags: tuple[str, ...], expected: str
) -> None:
    if case == "damaged member":
        member = committee / "members" / "member_1.safetensors"
        member.write_bytes(member.read_bytes()[:-4] + b"\0\0\0\0")
    mode = committee.stat().st_mode
    if case == "read-only":
        committee.chmod(0o555)
    before = files(committee)
    try:
        code, events, err = run(committee, *(() if "--steps" in flags else ("--steps", "100")), *flags)
    finally:
        committee.chmod(mode)
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith("grow_worker: error: ") and expected in err, err
    assert events == [{"event": "error", "reason": err.removeprefix("grow_worker: error: ").strip()}]
    assert files(committee) == before and not (committee / "growth").exists()


def test_a_staging_folder_of_another_request_is_refused(tmp_path: Path) -> None:
    task = Task("vel_1.500", np.array([1.5]))
    saved = Progress(100, 400, 0, 0, [1.5], "candidate_100.safetensors")
    (tmp_path / PROGRESS_NAME).write_text(json.dumps(asdict(saved)))
    assert start_progress(tmp_path, 0, task, 400, 0) == saved
    for grown_from, total, seed in ((1, 400, 0), (0, 300, 0), (0, 400, 1)):
        with pytest.raises(GrowthError, match="saved by a run with other settings"):
            start_progress(tmp_path, grown_from, task, total, seed)
    assert start_progress(tmp_path / "fresh", 0, task, 400, 0) == Progress(0, 400, 0, 0, [1.5], None)
