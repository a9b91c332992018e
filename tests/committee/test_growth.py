"""Growing a committee on disk (committee/growth.py): member K added and undone, the previous manifest kept, the
grown fields read back and checked, a crash after any one write leaving a committee that loads, and refusals."""

from __future__ import annotations

import shutil
import stat
from pathlib import Path

import numpy as np
import pytest
import yaml

from harness.tiny_committee import build_committee, member_checkpoint
from pacman_ros.committee import evaluate_cover, growth
from pacman_ros.committee import manifest as manifest_module
from pacman_ros.committee.directory import ARRAYS_NAME, MANIFEST_NAME, training_state_path
from pacman_ros.committee.growth import (
    GROWN_ARRAYS_NAME,
    PREVIOUS_MANIFEST_NAME,
    GrowthError,
    add_member,
    check_writable,
    grown_params,
    remove_member,
    staging_dir,
)
from pacman_ros.committee.manifest import (
    GROWN_SPLIT,
    ManifestError,
    TaskEntry,
    load_manifest,
    manifest_from_cover,
    write_manifest,
)
from pacman_ros.policy.checkpoint import read_training_tensors

HIDDEN = (8, 8)


@pytest.fixture(scope="module")
def template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A two-member committee with a gap at 1.5 m/s (members with training state) and a staged candidate."""
    root = tmp_path_factory.mktemp("growth")
    build_committee(root / "committee", (0.5, 2.5), 0.5, hidden=HIDDEN, training_state=True)
    member_checkpoint(root / "staged" / "candidate_300.safetensors", seed=9, hidden=HIDDEN, training_state=True)
    return root


@pytest.fixture()
def committee(template: Path, tmp_path: Path) -> Path:
    shutil.copytree(template, tmp_path, dirs_exist_ok=True)
    return tmp_path / "committee"


def staged(committee: Path) -> Path:
    return committee.parent / "staged" / "candidate_300.safetensors"


def files(directory: Path) -> dict[str, bytes]:
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def test_a_grown_member_joins_as_member_k_and_the_undo_restores_the_committee(committee: Path) -> None:
    before = (committee / MANIFEST_NAME).read_bytes()
    assert add_member(committee, staged(committee), np.array([1.5]), "vel_1.500", 0, "r1") == 2
    grown = load_manifest(committee)
    assert grown.k == 2 + 1 and yaml.safe_load((committee / MANIFEST_NAME).read_text())["k"] == 3
    member = grown.members[2]
    assert (member.name, member.checkpoint, member.grown_from, member.grow_request) == (
        "member_2",
        "members/member_2.safetensors",
        0,
        "r1",
    )
    assert member.representative.tolist() == [1.5] and "vel_1.500" in member.tasks
    assert [t.split for t in grown.tasks if t.task_id == "vel_1.500"] == [GROWN_SPLIT]
    # the committee covers the gap now: every membership, the uncovered tasks and the coverage follow the new member
    truth = evaluate_cover(np.stack([t.params for t in grown.tasks]), grown.representatives, 0.5)
    assert grown.coverage == truth.coverage > load_manifest_of(before, committee).coverage
    assert [grown.tasks[i].task_id for i in truth.memberships[2]] == member.tasks
    # the candidate's files, byte for byte: its training state is still bound to its checkpoint
    target = committee / "members" / "member_2.safetensors"
    assert target.read_bytes() == staged(committee).read_bytes()
    assert training_state_path(target).read_bytes() == training_state_path(staged(committee)).read_bytes()
    assert "train.log_alpha" in read_training_tensors(target)[1]
    assert (committee / PREVIOUS_MANIFEST_NAME).read_bytes() == before
    assert [p.tolist() for p in grown_params(grown)] == [[1.5]]
    assert grown_params(load_manifest_of(before, committee)) == []
    # the grown fields round-trip: loading and writing again changes no byte
    after = (committee / MANIFEST_NAME).read_bytes()
    write_manifest(committee, grown)
    assert (committee / MANIFEST_NAME).read_bytes() == after

    remove_member(committee, 2)
    assert (committee / MANIFEST_NAME).read_bytes() == before  # the task it was grown for goes with it
    assert (committee / PREVIOUS_MANIFEST_NAME).read_bytes() == after
    assert not target.exists() and not training_state_path(target).exists()
    assert load_manifest(committee).k == 2


def load_manifest_of(text: bytes, committee: Path):
    """The manifest of another version of committee.yaml, read in a directory of its own beside the members."""
    other = committee.parent / "other"
    other.mkdir(exist_ok=True)
    (other / MANIFEST_NAME).write_bytes(text)
    return load_manifest(other, verify_files=False)


def test_a_committee_written_before_growth_loads_and_writes_byte_identically(committee: Path) -> None:
    before = (committee / MANIFEST_NAME).read_bytes()
    assert b"grown_from" not in before and b"grow_request" not in before
    manifest = load_manifest(committee)
    assert all(m.grown_from is None and m.grow_request is None for m in manifest.members)
    write_manifest(committee, manifest)
    assert (committee / MANIFEST_NAME).read_bytes() == before


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("grown_from", 2, "a member listed before it"),
        ("grown_from", -1, "a member listed before it"),
        ("grown_from", True, "expected an integer"),
        ("grown_from", "0", "expected an integer"),
        ("grow_request", "", "a non-empty request id"),
        ("grow_request", 7, "expected a string"),
    ],
)
def test_bad_grown_fields_are_refused_naming_them(committee: Path, field: str, value: object, expected: str) -> None:
    add_member(committee, staged(committee), np.array([1.5]), "vel_1.500", 0, "r1")
    doc = yaml.safe_load((committee / MANIFEST_NAME).read_text())
    doc["members"][2][field] = value
    (committee / MANIFEST_NAME).write_text(yaml.safe_dump(doc, sort_keys=False))
    with pytest.raises(ManifestError, match=rf"members\[2\]\.{field}'?: .*{expected}"):
        load_manifest(committee)


class Crash(Exception):
    """The process dies here."""


def crash_at(monkeypatch: pytest.MonkeyPatch, n: int) -> list[Path]:
    """The n-th atomic write (from 0) of growth and of write_manifest raises before writing; returns the files
    written before it."""
    written: list[Path] = []
    real = growth.atomic_write

    def write(path: Path, data: bytes) -> None:
        if len(written) == n:
            raise Crash(path)
        real(path, data)
        written.append(path)

    monkeypatch.setattr(growth, "atomic_write", write)
    monkeypatch.setattr(manifest_module, "atomic_write", write)
    return written


def sidecar_committee(directory: Path) -> tuple[Path, np.ndarray]:
    """A 17-d committee (its arrays in the sidecar) grown once already, and the params of a task to grow for."""
    params = np.random.default_rng(0).uniform(0.0, 1.0, (12, 17))
    tasks = [TaskEntry(f"task_{i}", p, "train") for i, p in enumerate(params)]
    cover = evaluate_cover(params, params[[0, 5]], 0.3)
    write_manifest(directory, manifest_from_cover(cover, "metaworld_mt50_phi3", tasks, "manual", 0))
    candidate = directory.parent / "staged" / "candidate.safetensors"
    candidate.parent.mkdir(exist_ok=True)
    candidate.write_bytes(b"the ground copies a candidate's bytes; the worker validated them")
    add_member(directory, candidate, params[8], "task_8", 0, "first")
    return candidate, params[11]


@pytest.mark.parametrize("kind", ["inline", "sidecar"])
def test_a_crash_after_any_write_leaves_a_committee_that_loads(
    kind: str, committee: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if kind == "inline":
        candidate, params, task_id = staged(committee), np.array([1.5]), "vel_1.500"
    else:
        candidate, params = sidecar_committee(committee := tmp_path / "sidecar" / "committee")
        task_id = "grown_11"
        assert load_manifest(committee).arrays == GROWN_ARRAYS_NAME and (committee / ARRAYS_NAME).exists()
    k = load_manifest(committee).k
    template = committee.parent / "template"
    shutil.copytree(committee, template)
    with monkeypatch.context() as patch:
        written = crash_at(patch, 1_000)  # none crashes: the writes in order
        add_member(committee, candidate, params, task_id, 0, "r1")
    assert [p.name for p in written] == (
        ["member_2.safetensors", "member_2.training.safetensors", PREVIOUS_MANIFEST_NAME, MANIFEST_NAME]
        if kind == "inline"
        else ["member_3.safetensors", PREVIOUS_MANIFEST_NAME, ARRAYS_NAME, MANIFEST_NAME]
    )
    for n in range(len(written)):
        shutil.rmtree(committee)
        shutil.copytree(template, committee)
        with monkeypatch.context() as patch:
            crash_at(patch, n)
            with pytest.raises(Crash):
                add_member(committee, candidate, params, task_id, 0, "r1")
        assert load_manifest(committee, verify_files=True).k == k, f"crash before write {n}"
        assert add_member(committee, candidate, params, task_id, 0, "r1") == k  # and it can grow again
        assert load_manifest(committee, verify_files=True).k == k + 1
    if kind == "sidecar":  # the two sidecar names alternate: the old yaml's arrays stay until the new yaml
        assert load_manifest(committee).arrays == ARRAYS_NAME


@pytest.mark.parametrize("part", [".", "members"])
def test_a_read_only_committee_is_refused_before_anything_is_written(committee: Path, part: str) -> None:
    target = (committee / part).resolve()
    before = files(committee)
    mode = target.stat().st_mode
    target.chmod(0o555)
    try:
        if stat.S_IMODE(target.stat().st_mode) & 0o222:
            pytest.skip("chmod does not take write permission away on this filesystem")
        # refused for root too, who could write it anyway: no write bit for anyone says the committee is not to change
        for attempt in (
            lambda: check_writable(committee),
            lambda: add_member(committee, staged(committee), np.array([1.5]), "vel_1.500", 0, "r1"),
            lambda: remove_member(committee, 1),
        ):
            with pytest.raises(GrowthError, match=f"^{target}: the committee directory is read-only"):
                attempt()
    finally:
        target.chmod(mode)
    assert files(committee) == before


def test_only_the_last_grown_member_is_removed(committee: Path) -> None:
    with pytest.raises(GrowthError, match=r"members\[1\]\.grown_from: not set; a member from training is never"):
        remove_member(committee, 1)
    add_member(committee, staged(committee), np.array([1.5]), "vel_1.500", 0, "r1")
    before = files(committee)
    for index in (0, 1, 3):
        with pytest.raises(GrowthError, match=rf"members\[{index}\]: only the last member \(2\) can be removed"):
            remove_member(committee, index)
    assert files(committee) == before


def test_bad_requests_are_refused_and_write_nothing(committee: Path) -> None:
    before = files(committee)
    candidate = staged(committee)
    for call, expected in (
        (lambda: add_member(committee, candidate, np.array([1.5]), "vel_0.809", 0, "r1"), "'vel_0.809': the manifest"),
        (lambda: add_member(committee, candidate, np.array([1.5]), "vel_1.500", 2, "r1"), "grown_from: .* 0..1"),
        (lambda: add_member(committee, candidate, np.array([1.5, 2.0]), "vel_1.500", 0, "r1"), "representative: "),
        (lambda: add_member(committee, candidate, np.array([1.5]), "vel_1.500", 0, "../r1"), "request id '../r1'"),
        (lambda: staging_dir(committee, ".hidden"), "request id '.hidden'"),
    ):
        with pytest.raises(GrowthError, match=expected):
            call()
    assert files(committee) == before
    assert staging_dir(committee, "r-1.b_2") == committee / "growth" / "r-1.b_2"


def test_a_task_the_manifest_lists_keeps_its_entry(committee: Path) -> None:
    add_member(committee, staged(committee), np.array([1.911]), "vel_1.911", 0, "r1")
    grown = load_manifest(committee)
    assert [t.split for t in grown.tasks if t.task_id == "vel_1.911"] == ["train"]
    assert len(grown.tasks) == len(load_manifest_of((committee / PREVIOUS_MANIFEST_NAME).read_bytes(), committee).tasks)


def test_the_new_members_file_name_may_not_be_another_members(committee: Path) -> None:
    manifest = load_manifest(committee)
    members = committee / "members"
    (members / "member_1.safetensors").rename(members / "member_2.safetensors")
    (members / "member_1.training.safetensors").rename(members / "member_2.training.safetensors")
    manifest.members[1].checkpoint = "members/member_2.safetensors"
    write_manifest(committee, manifest)
    with pytest.raises(GrowthError, match="member_2.safetensors: another member's file has this name"):
        add_member(committee, staged(committee), np.array([1.5]), "vel_1.500", 0, "r1")
