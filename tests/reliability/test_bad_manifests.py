"""committee.yaml that is malformed or lies, through load_manifest: refused with the file and the field,
and nothing in it is ever executed, neither YAML python tags nor pickles in the sidecar or a member file.
"""

from __future__ import annotations

import io
import math
import os
import pickle
import shutil
import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from pacman_ros.committee.cover import evaluate_cover
from pacman_ros.committee.directory import ARRAYS_NAME, MANIFEST_NAME, checkpoint_path, sha256_file
from pacman_ros.committee.manifest import (
    Manifest,
    ManifestError,
    TaskEntry,
    load_manifest,
    manifest_from_cover,
    write_manifest,
)
from pacman_ros.policy.checkpoint import CheckpointError
from pacman_ros.policy.inference import load_policy
from pacman_ros.rl.ensemble_checkpoint import init_policy_checkpoint
from pacman_ros.tasks.registry import get_family

RELIABLE = settings.get_profile("reliability")
FUZZ = settings(RELIABLE, max_examples=4 * RELIABLE.max_examples)  # a load is about a millisecond


# -- a real committee directory ----------------------------------------------------------------------
def _manifest(params: np.ndarray, ids: list[str], family: str, reps: list[int], epsilon: float) -> Manifest:
    tasks = [TaskEntry(i, p, "train") for i, p in zip(ids, params)]
    return manifest_from_cover(evaluate_cover(params, params[reps], epsilon), family, tasks, "manual", 0)


@pytest.fixture(scope="module")
def committee_template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """halfcheetah_vel, K=3 over the 30 training tasks, one (untrained) checkpoint per member, hashed."""
    family = get_family("halfcheetah_vel")
    manifest = _manifest(family.params_matrix(), [t.task_id for t in family.tasks()], family.name, [0, 1, 2], 0.5)
    directory = tmp_path_factory.mktemp("template") / "committee"
    for member in manifest.members:
        member.checkpoint = f"members/{member.name}.safetensors"
        path = init_policy_checkpoint(
            directory / member.checkpoint,
            family=family.name,
            obs_dim=17,
            act_dim=6,
            param_dim=1,
            seed=member.index,
            hidden=(8,),
        )
        member.sha256 = sha256_file(path)
    write_manifest(directory, manifest)
    load_manifest(directory)  # the starting point is valid
    return directory


@pytest.fixture()
def committee(committee_template: Path, tmp_path: Path) -> Path:
    """A fresh copy of the valid committee directory for one test to damage."""
    return Path(shutil.copytree(committee_template, tmp_path / "committee"))


@pytest.fixture()
def wide_committee(tmp_path: Path) -> Path:
    """d=20 > INLINE_MAX_DIM: the parameter arrays live in the params.npz sidecar."""
    params = np.random.default_rng(0).uniform(0.0, 1.0, size=(10, 20))
    directory = tmp_path / "wide"
    write_manifest(directory, _manifest(params, [f"t{i}" for i in range(10)], "toy", [0, 5], 0.9))
    return directory


def read_doc(directory: Path) -> dict:
    return yaml.safe_load((directory / MANIFEST_NAME).read_text())


def write_doc(directory: Path, doc: object) -> None:
    (directory / MANIFEST_NAME).write_text(yaml.safe_dump(doc, sort_keys=False))


def refused(directory: Path, *words: str) -> ManifestError:
    """load_manifest refuses the directory; the reason names the file and contains ``words``."""
    with pytest.raises(ManifestError) as caught:
        load_manifest(directory)
    message = str(caught.value)
    assert str(directory) in message, message
    for word in words:
        assert word in message, f"{word!r} not in: {message[:400]}"
    return caught.value


# -- malformed and lying fields ----------------------------------------------------------------------
def _set(*path_and_value: object) -> Callable[[dict], None]:
    *path, value = path_and_value

    def change(doc: dict) -> None:
        node = doc
        for key in path[:-1]:
            node = node[key]  # type: ignore[index]
        node[path[-1]] = value  # type: ignore[index]

    return change


def _delete(*path: object) -> Callable[[dict], None]:
    def change(doc: dict) -> None:
        node = doc
        for key in path[:-1]:
            node = node[key]  # type: ignore[index]
        del node[path[-1]]  # type: ignore[arg-type]

    return change


def _drop_member(doc: dict) -> None:
    doc["members"].pop()


def _duplicate_task_id(doc: dict) -> None:
    doc["tasks"][1]["task_id"] = doc["tasks"][0]["task_id"]


def _covered_as_uncovered(doc: dict) -> None:
    doc["uncovered"] = [doc["members"][0]["tasks"][0]]


def _move_task(doc: dict) -> None:
    """A member claims a task that is not within epsilon of its representative."""
    far = next(t["task_id"] for t in doc["tasks"] if t["task_id"] not in doc["members"][0]["tasks"])
    doc["members"][0]["tasks"].append(far)


REQUIRED_TOP = [
    "format",
    "family",
    "norm",
    "epsilon",
    "k",
    "method",
    "seed",
    "param_dim",
    "members",
    "tasks",
    "coverage",
]
BAD_FIELDS: dict[str, tuple[Callable[[dict], None], tuple[str, ...]]] = {
    **{f"missing {key}": (_delete(key), (f"'{key}'",)) for key in REQUIRED_TOP},
    **{
        f"missing members[1].{key}": (_delete("members", 1, key), (f"members[1].{key}",))
        for key in ("index", "name", "representative", "tasks")
    },
    **{
        f"missing tasks[2].{key}": (_delete("tasks", 2, key), (f"tasks[2].{key}",))
        for key in ("task_id", "split", "params")
    },
    "k bigger than the members": (_set("k", 4), ("k=4",)),
    "k smaller than the members": (_set("k", 2), ("k=2",)),
    "a member missing for k": (_drop_member, ("k=3",)),
    "k zero": (_set("k", 0), ("'k'",)),
    "k a float": (_set("k", 3.0), ("'k'", "integer")),
    "k a string": (_set("k", "3"), ("'k'", "integer")),
    "format of another tool": (_set("format", "pacman-committee/0"), ("'format'",)),
    "epsilon negative": (_set("epsilon", -0.5), ("'epsilon'",)),
    "epsilon NaN": (_set("epsilon", math.nan), ("'epsilon'",)),
    "epsilon inf": (_set("epsilon", math.inf), ("'epsilon'",)),
    "epsilon a string": (_set("epsilon", "0.5"), ("'epsilon'", "number")),
    "epsilon a bool": (_set("epsilon", True), ("'epsilon'",)),
    "norm unknown": (_set("norm", "l1"), ("'norm'", "linf")),
    "method unknown": (_set("method", "magic"), ("'method'", "gia")),
    "param_dim lies": (_set("param_dim", 2), ("representative",)),
    "representative too long": (_set("members", 0, "representative", [0.5, 0.5]), ("members[0].representative",)),
    "representative NaN": (_set("members", 0, "representative", [math.nan]), ("members[0].representative",)),
    "representative text": (_set("members", 0, "representative", ["0.5"]), ("members[0].representative",)),
    "task params inf": (_set("tasks", 0, "params", [math.inf]), ("tasks[0].params",)),
    "split unknown": (_set("tasks", 0, "split", "validation"), ("tasks[0].split", "train")),
    "duplicate task ids": (_duplicate_task_id, ("unique task ids",)),
    "index out of order": (_set("members", 0, "index", 2), ("members[0].index",)),
    "duplicate member names": (_set("members", 1, "name", "member_0"), ("unique names",)),
    "membership lies": (_move_task, ("members[0].tasks", "within epsilon")),
    "member task unknown": (_set("members", 0, "tasks", ["vel_9.999"]), ("members[0].tasks",)),
    "uncovered lies": (_covered_as_uncovered, ("uncovered", "no representative covers")),
    "coverage lies": (_set("coverage", 0.123), ("coverage",)),
    "unknown top field": (_set("exec", "rm -rf /"), ("unknown field", "exec")),
    "unknown member field": (_set("members", 0, "command", "x"), ("unknown field", "command")),
    "members a mapping": (_set("members", {"0": {}}), ("'members'", "list")),
    "tasks a string": (_set("tasks", "vel_1.000"), ("'tasks'", "list")),
    "checkpoint outside (..)": (_set("members", 0, "checkpoint", "../elsewhere.safetensors"), ("inside it",)),
    "checkpoint outside (nested ..)": (_set("members", 0, "checkpoint", "members/../../x.safetensors"), ("inside it",)),
    "checkpoint absolute": (_set("members", 0, "checkpoint", "/etc/passwd"), ("inside it",)),
    "checkpoint not a string": (_set("members", 0, "checkpoint", 7), ("members[0].checkpoint",)),
    "sha256 upper case": (_set("members", 0, "sha256", "A" * 64), ("64 lowercase hex",)),
    "sha256 short": (_set("members", 0, "sha256", "abc"), ("64 lowercase hex",)),
    "sha256 of another file": (_set("members", 0, "sha256", "0" * 64), ("members[0].sha256",)),
    "sha256 without checkpoint": (_delete("members", 0, "checkpoint"), ("since sha256 is given",)),
}


@pytest.mark.parametrize("case", sorted(BAD_FIELDS))
def test_malformed_or_lying_fields_are_refused_with_the_field(case: str, committee: Path) -> None:
    change, words = BAD_FIELDS[case]
    doc = read_doc(committee)
    change(doc)
    write_doc(committee, doc)
    refused(committee, *words)


@pytest.mark.parametrize(
    "text, words",
    [
        (b"", ("expected a mapping",)),
        (b"- just\n- a list\n", ("expected a mapping",)),
        (b"'a scalar'\n", ("expected a mapping",)),
        (b"\xff\xfe\x00garbage", ("not readable YAML",)),
        (b"members: [unclosed\n", ("not readable YAML",)),
        (b"k: 1\nk: 2\n\tbad: indentation\n", ("not readable YAML",)),
    ],
)
def test_unparseable_files_are_refused(text: bytes, words: tuple[str, ...], committee: Path) -> None:
    (committee / MANIFEST_NAME).write_bytes(text)
    refused(committee, *words)


def test_a_missing_manifest_is_refused(tmp_path: Path) -> None:
    refused(tmp_path, "no such file")


def test_a_member_file_changed_after_hashing_is_refused(committee: Path) -> None:
    """The member sha256 covers the whole file, whatever the checkpoint's own sha256 would say."""
    member_file = committee / "members" / "member_1.safetensors"
    data = member_file.read_bytes()
    spot = data.index(b'action_high\\": [1.0') + len(b'action_high\\": [')
    member_file.write_bytes(data[:spot] + b"9" + data[spot + 1 :])  # still valid JSON, a bound of 9
    with pytest.raises(CheckpointError, match="corrupt"):
        load_policy(member_file)  # the checkpoint's sha256 covers its metadata too
    refused(committee, "members[1].sha256")


# -- generated damage: load_manifest refuses it with ManifestError or loads a valid committee ---------
def _paths(node: object, prefix: tuple = ()) -> list[tuple]:
    """Every place in the parsed document, containers and leaves."""
    out = [prefix]
    if isinstance(node, dict):
        for key, value in node.items():
            out += _paths(value, prefix + (key,))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out += _paths(value, prefix + (i,))
    return out


DELETE = object()
YAML_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**63), 2**63) | st.floats() | st.text(max_size=12),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3),
    max_leaves=6,
)


def test_generated_damage_is_refused_or_loads_a_consistent_committee(committee: Path, tmp_path: Path) -> None:
    original = read_doc(committee)
    places = _paths(original)[1:]

    @FUZZ
    @given(edits=st.lists(st.tuples(st.sampled_from(places), YAML_VALUES | st.just(DELETE)), min_size=1, max_size=3))
    def check(edits: list[tuple[tuple, object]]) -> None:
        doc = yaml.safe_load(yaml.safe_dump(original))
        for place, value in edits:
            try:
                (_delete if value is DELETE else _set)(*place, *(() if value is DELETE else (value,)))(doc)
            except (KeyError, IndexError, TypeError):
                continue  # an earlier edit removed or replaced this place
        write_doc(committee, doc)
        try:
            manifest = load_manifest(committee)
        except ManifestError as err:
            assert str(committee) in str(err)
            return
        # accepted: then it is a committee that writes and reads back the same
        again = tmp_path / "again"
        write_manifest(again, manifest)
        assert load_manifest(again).representatives.tolist() == manifest.representatives.tolist()

    check()


@pytest.mark.parametrize(
    "place",
    [
        ("epsilon",),
        ("coverage",),
        ("members", 0, "representative"),
        ("tasks", 0, "params"),
    ],
)
def test_integers_beyond_float_range_are_refused(place: tuple, committee: Path) -> None:
    doc = read_doc(committee)
    huge = 10**400
    _set(*place, [huge] if place[0] in ("members", "tasks") else huge)(doc)
    write_doc(committee, doc)
    refused(committee, place[0])


# -- nothing in a committee directory ever runs ------------------------------------------------------
PYTHON_TAGS = [
    "!!python/object/apply:os.mkdir [{marker}]",
    "!!python/object/apply:subprocess.check_call [[mkdir, {marker}]]",
    "!!python/object/new:os.mkdir [{marker}]",
    "!!python/name:os.mkdir",
    "!!python/module:os",
]


@pytest.mark.parametrize("tag", PYTHON_TAGS)
@pytest.mark.parametrize("where", ["document", "family", "member name", "epsilon"])
def test_yaml_python_tags_are_refused_and_never_run(
    tag: str, where: str, committee: Path, marker: Path, tmp_path: Path
) -> None:
    if "apply" in tag:  # the payload is live: PyYAML's unsafe loader runs it
        canary = tmp_path / "canary"
        yaml.unsafe_load(tag.format(marker=canary))
        assert canary.is_dir()
    value = tag.format(marker=marker)
    text = (committee / MANIFEST_NAME).read_text()
    if where == "document":
        text = value + "\n"
    elif where == "family":
        text = text.replace("family: halfcheetah_vel", f"family: {value}")
    elif where == "member name":
        text = text.replace("name: member_1", f"name: {value}")
    else:
        text = text.replace("epsilon: 0.5", f"epsilon: {value}")
    (committee / MANIFEST_NAME).write_text(text)
    refused(committee, "not readable YAML")
    assert not marker.exists()


def _alias_bomb(levels: int) -> str:
    """A YAML list of 9**levels strings if expanded, written in a few hundred bytes (aliases share, not copy)."""
    node = "&a0 [" + ", ".join(["x"] * 9) + "]"
    for i in range(1, levels):
        node = f"&a{i} [{node}, " + ", ".join([f"*a{i - 1}"] * 8) + "]"
    return node


def test_a_yaml_alias_bomb_in_an_unknown_field_is_refused_unexpanded(committee: Path) -> None:
    text = (committee / MANIFEST_NAME).read_text() + f"bomb: {_alias_bomb(10)}\n"  # 9**10 leaves if expanded
    (committee / MANIFEST_NAME).write_text(text)
    # Expanded, the bomb would take hours and all the memory: the refusal must come at all, in a generous minute.
    answer: list[BaseException] = []

    def read() -> None:
        try:
            answer.append(refused(committee, "unknown field", "bomb"))
        except BaseException as err:  # a wrong reason: raised below, in the test's thread
            answer.append(err)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(timeout=60)
    assert answer, "load_manifest did not answer within 60 s: the alias bomb was expanded"
    if not isinstance(answer[0], ManifestError):
        raise answer[0]


def test_a_yaml_alias_bomb_in_a_checked_field_gets_a_bounded_reason(committee: Path) -> None:
    text = (committee / MANIFEST_NAME).read_text()
    start = text.index("uncovered:")
    end = text.find("\n", start)
    text = text[:start] + f"uncovered: {_alias_bomb(6)}" + (text[end:] if end >= 0 else "\n")
    (committee / MANIFEST_NAME).write_text(text)
    err = refused(committee, "uncovered")
    assert len(str(err)) < 10_000


def test_a_pickled_sidecar_is_refused_and_never_runs(
    wide_committee: Path, marker: Path, payload: type, tmp_path: Path
) -> None:
    def pickled(armed: object) -> bytes:
        buf = io.BytesIO()
        np.savez(buf, representatives=np.array([armed], dtype=object), task_params=np.zeros((10, 20)))
        return buf.getvalue()

    with np.load(io.BytesIO(pickled(payload(tmp_path / "canary"))), allow_pickle=True) as live:
        live["representatives"]  # the payload is live: an unsafe load runs it
    assert (tmp_path / "canary").is_dir()
    data = pickled(payload(marker))
    (wide_committee / ARRAYS_NAME).write_bytes(data)
    doc = read_doc(wide_committee)
    doc["arrays"]["sha256"] = sha256_file(wide_committee / ARRAYS_NAME)  # the hash agrees: only the content is bad
    write_doc(wide_committee, doc)
    refused(wide_committee, ARRAYS_NAME)
    assert not marker.exists()


def test_a_member_file_that_is_a_pickle_passes_the_hash_but_never_loads(
    committee: Path, marker: Path, payload: type
) -> None:
    """A manifest can only vouch for bytes; the checkpoint loader is what refuses them."""
    member_file = committee / "members" / "member_2.safetensors"
    member_file.write_bytes(pickle.dumps({"actor.mean.weight": payload(marker)}))
    doc = read_doc(committee)
    doc["members"][2]["sha256"] = sha256_file(member_file)
    write_doc(committee, doc)
    manifest = load_manifest(committee)
    with pytest.raises(CheckpointError, match="not a safetensors file"):
        load_policy(checkpoint_path(committee, manifest.members[2]))
    assert not marker.exists()


def test_a_member_symlinked_outside_the_committee_is_refused(committee: Path, tmp_path: Path) -> None:
    outside = tmp_path / "outside.safetensors"
    member_file = committee / "members" / "member_0.safetensors"
    os.replace(member_file, outside)
    member_file.symlink_to(outside)
    refused(committee, "members[0].checkpoint")
