"""The committee manifest: round trips (inline and with the .npz sidecar) and a clear error for anything malformed."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
import yaml

from pacman_ros.committee import build_cover, evaluate_cover
from pacman_ros.committee.control_period import control_period, rate_problem
from pacman_ros.committee.directory import ARRAYS_NAME, MANIFEST_NAME, checkpoint_path
from pacman_ros.committee.manifest import (
    Manifest,
    ManifestError,
    TaskEntry,
    load_manifest,
    manifest_from_cover,
    write_manifest,
)


def velocity_manifest() -> Manifest:
    params = np.linspace(0.0, 3.0, 13)[:, None]
    tasks = [TaskEntry(f"vel_{v:.3f}", np.array([v]), "train") for v in params[:, 0]]
    cover = build_cover(params, 3, 0.3, "gia")
    return manifest_from_cover(cover, "halfcheetah_vel", tasks, "gia", 0)


def embedding_manifest(phi3_train: tuple[np.ndarray, list[str]]) -> Manifest:
    params, names = phi3_train
    cover = evaluate_cover(params, params[[0, 10, 20]], 0.8)
    return manifest_from_cover(
        cover, "metaworld_mt50_phi3", [TaskEntry(n, p, "train") for n, p in zip(names, params)], "manual", 0
    )


def assert_same(a: Manifest, b: Manifest) -> None:
    assert (a.family, a.norm, a.epsilon, a.method, a.seed, a.k, a.coverage) == (
        b.family,
        b.norm,
        b.epsilon,
        b.method,
        b.seed,
        b.k,
        b.coverage,
    )
    np.testing.assert_array_equal(a.representatives, b.representatives)
    assert [m.tasks for m in a.members] == [m.tasks for m in b.members]
    assert [(m.checkpoint, m.sha256) for m in a.members] == [(m.checkpoint, m.sha256) for m in b.members]
    assert [t.task_id for t in a.tasks] == [t.task_id for t in b.tasks]
    np.testing.assert_array_equal(np.stack([t.params for t in a.tasks]), np.stack([t.params for t in b.tasks]))
    assert a.uncovered == b.uncovered


def test_round_trip_low_dimensional_is_plain_yaml(tmp_path: Path) -> None:
    m = velocity_manifest()
    path = write_manifest(tmp_path / "committee", m)
    assert path == tmp_path / "committee" / MANIFEST_NAME
    assert sorted(p.name for p in path.parent.iterdir()) == [MANIFEST_NAME]  # no sidecar, no temp files left
    doc = yaml.safe_load(path.read_text())
    assert doc["k"] == 3 and doc["members"][0]["representative"] == [float(m.members[0].representative[0])]
    assert_same(load_manifest(path.parent), m)


def test_round_trip_3072_d_uses_a_checked_sidecar(tmp_path: Path, phi3_train: tuple[np.ndarray, list[str]]) -> None:
    m = embedding_manifest(phi3_train)
    path = write_manifest(tmp_path, m)
    doc = yaml.safe_load(path.read_text())
    assert doc["arrays"]["file"] == ARRAYS_NAME
    assert doc["arrays"]["sha256"] == hashlib.sha256((tmp_path / ARRAYS_NAME).read_bytes()).hexdigest()
    assert len(path.read_text()) < 10_000  # the yaml stays readable: no 3072-d vectors in it
    loaded = load_manifest(tmp_path)
    assert_same(loaded, m)
    assert loaded.select(phi3_train[0][10]).member == 1


def test_the_control_period_is_recorded_else_the_familys(tmp_path: Path) -> None:
    m = velocity_manifest()
    assert m.control_period_s is None and control_period(m) == 0.05  # written before the field: HalfCheetah's dt
    m.control_period_s = 0.02
    path = write_manifest(tmp_path, m)
    assert yaml.safe_load(path.read_text())["control_period_s"] == 0.02
    assert control_period(load_manifest(tmp_path)) == 0.02


def test_a_rate_more_than_one_percent_off_the_period_is_named_with_both_numbers() -> None:
    assert rate_problem(20.0, 0.05) == "" and rate_problem(20.19, 0.05) == "" and rate_problem(50.0, None) == ""
    problem = rate_problem(50.0, 0.05)
    assert "rate_hz 50" in problem and "0.05 s (20 Hz)" in problem and "allow_rate_mismatch" in problem


def test_select_uses_the_cover(tmp_path: Path) -> None:
    m = load_manifest(write_manifest(tmp_path, velocity_manifest()).parent)
    sel = m.select(np.array([m.members[2].representative[0] + 0.1]))
    assert sel.member == 2 and sel.covered
    assert not m.select(np.array([100.0])).covered
    with pytest.raises(ValueError, match="length 1"):
        m.select(np.array([1.0, 2.0]))


def test_checkpoints_are_relative_and_hash_checked(tmp_path: Path) -> None:
    m = velocity_manifest()
    ckpt = tmp_path / "members" / "member_0.safetensors"
    ckpt.parent.mkdir(parents=True)
    ckpt.write_bytes(b"weights")
    m.members[0].checkpoint = "members/member_0.safetensors"
    m.members[0].sha256 = hashlib.sha256(b"weights").hexdigest()
    write_manifest(tmp_path, m)
    loaded = load_manifest(tmp_path)
    assert checkpoint_path(tmp_path, loaded.members[0]) == ckpt
    with pytest.raises(ManifestError, match="no checkpoint"):
        checkpoint_path(tmp_path, loaded.members[1])
    ckpt.write_bytes(b"other weights")
    with pytest.raises(ManifestError, match=r"members\[0\]\.sha256"):
        load_manifest(tmp_path)
    ckpt.unlink()  # an absent checkpoint is allowed: the committee may not be trained yet
    assert load_manifest(tmp_path).members[0].checkpoint == "members/member_0.safetensors"


def test_write_refuses_an_invalid_manifest_and_writes_nothing(tmp_path: Path) -> None:
    m = velocity_manifest()
    m.members[0].checkpoint = "/etc/passwd"
    with pytest.raises(ManifestError, match="relative to the committee directory"):
        write_manifest(tmp_path / "c", m)
    assert not (tmp_path / "c").exists()


def test_manifest_from_cover_rejects_a_cover_of_other_tasks() -> None:
    cover = build_cover(np.linspace(0, 3, 13)[:, None], 3, 0.3)
    tasks = [TaskEntry(f"t{i}", np.array([10.0 + i]), "train") for i in range(13)]
    with pytest.raises(ValueError, match="not computed on these tasks"):
        manifest_from_cover(cover, "halfcheetah_vel", tasks, "gia", 0)


def edit(doc: dict, change: str) -> None:
    """Apply one named corruption to a parsed committee.yaml."""
    if change == "norm":
        doc["norm"] = "l1"
    elif change == "epsilon_zero":
        doc["epsilon"] = 0.0
    elif change == "epsilon_text":
        doc["epsilon"] = "small"
    elif change == "k_mismatch":
        doc["k"] = 4
    elif change == "member_unknown_task":
        doc["members"][0]["tasks"].append("vel_9.999")
    elif change == "member_lies":
        doc["members"][0]["tasks"] = doc["members"][0]["tasks"][1:]
    elif change == "uncovered_lies":
        doc["uncovered"] = []
    elif change == "coverage_lies":
        doc["coverage"] = 1.0
    elif change == "bad_sha":
        doc["members"][0].update(checkpoint="members/m0.safetensors", sha256="XYZ")
    elif change == "sha_without_checkpoint":
        doc["members"][0]["sha256"] = "0" * 64
    elif change == "escaping_checkpoint":
        doc["members"][0]["checkpoint"] = "../elsewhere.safetensors"
    elif change == "wrong_dim":
        doc["members"][1]["representative"] = [0.5, 0.5]
    elif change == "nan_param":
        doc["tasks"][0]["params"] = [float("nan")]
    elif change == "duplicate_task":
        doc["tasks"][1]["task_id"] = doc["tasks"][0]["task_id"]
    elif change == "bad_split":
        doc["tasks"][0]["split"] = "validation"
    elif change == "unknown_key":
        doc["colour"] = "blue"
    elif change == "index_order":
        doc["members"][0]["index"] = 2
    elif change == "seed_float":
        doc["seed"] = 0.5
    elif change == "format":
        doc["format"] = "something-else/9"
    elif change == "missing_members":
        del doc["members"]
    elif change == "control_period_negative":
        doc["control_period_s"] = -0.05
    elif change == "control_period_text":
        doc["control_period_s"] = "fast"


CORRUPTIONS = {
    "norm": "'norm'",
    "epsilon_zero": "'epsilon'",
    "epsilon_text": "'epsilon'",
    "k_mismatch": "'members'",
    "member_unknown_task": r"'members\[0\]\.tasks'",
    "member_lies": r"'members\[0\]\.tasks'",
    "uncovered_lies": "'uncovered'",
    "coverage_lies": "'coverage'",
    "bad_sha": r"'members\[0\]\.sha256'",
    "sha_without_checkpoint": r"'members\[0\]\.checkpoint'",
    "escaping_checkpoint": r"'members\[0\]\.checkpoint'",
    "wrong_dim": r"'members\[1\]\.representative'",
    "nan_param": r"'tasks\[0\]\.params'",
    "duplicate_task": "task_id",
    "bad_split": r"'tasks\[0\]\.split'",
    "unknown_key": "unknown field",
    "index_order": r"'members\[0\]\.index'",
    "seed_float": "'seed'",
    "format": "'format'",
    "missing_members": "'members'",
    "control_period_negative": "'control_period_s'",
    "control_period_text": "'control_period_s'",
}


@pytest.mark.parametrize("change", sorted(CORRUPTIONS))
def test_malformed_manifests_name_the_file_and_field(tmp_path: Path, change: str) -> None:
    path = write_manifest(tmp_path, velocity_manifest())
    doc = yaml.safe_load(path.read_text())
    edit(doc, change)
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ManifestError, match=CORRUPTIONS[change]) as err:
        load_manifest(tmp_path)
    assert str(path) in str(err.value)


def test_unreadable_and_missing_manifests(tmp_path: Path) -> None:
    with pytest.raises(ManifestError, match="no such file"):
        load_manifest(tmp_path)
    (tmp_path / MANIFEST_NAME).write_text("members: [unclosed")
    with pytest.raises(ManifestError, match="not readable YAML"):
        load_manifest(tmp_path)
    (tmp_path / MANIFEST_NAME).write_text("- a list\n")
    with pytest.raises(ManifestError, match="mapping"):
        load_manifest(tmp_path)


def test_a_tampered_or_missing_sidecar_is_refused(tmp_path: Path, phi3_train: tuple[np.ndarray, list[str]]) -> None:
    write_manifest(tmp_path, embedding_manifest(phi3_train))
    sidecar = tmp_path / ARRAYS_NAME
    data = bytearray(sidecar.read_bytes())
    data[-100] ^= 0xFF
    sidecar.write_bytes(bytes(data))
    with pytest.raises(ManifestError, match=r"'arrays\.sha256'"):
        load_manifest(tmp_path)
    sidecar.unlink()
    with pytest.raises(ManifestError, match=r"'arrays\.file'"):
        load_manifest(tmp_path)


def test_a_sidecar_with_pickled_objects_is_refused(tmp_path: Path, phi3_train: tuple[np.ndarray, list[str]]) -> None:
    path = write_manifest(tmp_path, embedding_manifest(phi3_train))
    sidecar = tmp_path / ARRAYS_NAME
    objects = np.empty(3, dtype=object)
    np.savez(sidecar, representatives=objects, task_params=objects)
    doc = yaml.safe_load(path.read_text())
    doc["arrays"]["sha256"] = hashlib.sha256(sidecar.read_bytes()).hexdigest()
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ManifestError, match="representatives"):
        load_manifest(tmp_path)


def test_yaml_anchors_and_aliases_are_refused_and_never_written(tmp_path: Path) -> None:
    path = write_manifest(tmp_path, velocity_manifest())
    text = path.read_text()
    assert "&" not in text and "*" not in text
    path.write_text(text.replace("norm: linf", "norm: &n linf").replace("method: gia", "method: *n"))
    with pytest.raises(ManifestError, match=r"field 'norm': expected no YAML anchors or aliases.*anchor &n at line"):
        load_manifest(tmp_path)
    path.write_text(text.replace("method: gia", "method: *n"))  # an alias without its anchor
    with pytest.raises(ManifestError, match=r"field 'method': .*alias \*n"):
        load_manifest(tmp_path)


def test_refusals_quote_a_bounded_summary_of_the_value(tmp_path: Path) -> None:
    path = write_manifest(tmp_path, velocity_manifest())
    text = path.read_text()
    path.write_text(text.replace("family: halfcheetah_vel", "family: [" + "'abc', " * 50_000 + "]"))
    with pytest.raises(ManifestError, match=r"field 'family': expected a string; got list of 50000 item\(s\)") as err:
        load_manifest(tmp_path)
    assert len(str(err.value)) < 500
    path.write_text(text.replace("epsilon: 0.3", "epsilon: 1" + "0" * 400))
    with pytest.raises(ManifestError, match="'epsilon': expected a number within float64 range") as err:
        load_manifest(tmp_path)
    assert len(str(err.value)) < 500


@pytest.mark.parametrize("link", ["file", "directory"])
def test_a_checkpoint_that_leads_outside_the_committee_is_refused(link: str, tmp_path: Path) -> None:
    outside, committee = tmp_path / "outside", tmp_path / "committee"
    (outside / "members").mkdir(parents=True)
    (outside / "members" / "member_0.safetensors").write_bytes(b"weights")
    m = velocity_manifest()
    m.members[0].checkpoint = "members/member_0.safetensors"
    write_manifest(committee, m)
    if link == "directory":
        (committee / "members").symlink_to(outside / "members")
    else:
        (committee / "members").mkdir()
        (committee / "members" / "member_0.safetensors").symlink_to(outside / "members" / "member_0.safetensors")
    with pytest.raises(ManifestError, match=r"members\[0\]\.checkpoint.*inside the committee directory"):
        load_manifest(committee)
    with pytest.raises(ManifestError, match=r"members\[0\]\.checkpoint"):
        checkpoint_path(committee, m.members[0])


def test_a_checkpoint_symlink_that_stays_inside_the_committee_is_accepted(tmp_path: Path) -> None:
    m = velocity_manifest()
    m.members[0].checkpoint = "members/latest.safetensors"
    (tmp_path / "members").mkdir()
    (tmp_path / "members" / "step_100.safetensors").write_bytes(b"weights")
    (tmp_path / "members" / "latest.safetensors").symlink_to("step_100.safetensors")
    write_manifest(tmp_path, m)
    assert checkpoint_path(tmp_path, load_manifest(tmp_path).members[0]) == tmp_path / m.members[0].checkpoint
