"""The committee manifest: one directory that says who the members are and which tasks each serves.

``committee.yaml`` is meant to be read by people, so parameter vectors of more than
``INLINE_MAX_DIM`` numbers (e.g. 3072-d text embeddings) go to a sidecar ``params.npz`` that the
yaml names together with its sha256. Everything is validated on load, including that the stored
memberships really follow from the stored representatives and epsilon: a manifest that lies is
refused, with the file, the field and what was expected (the field readers: manifest_fields.py;
the directory's layout: directory.py).
"""

from __future__ import annotations

import io
import math
import re
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

import numpy as np
import yaml

from pacman_ros.committee import METHODS
from pacman_ros.committee.cover import NORMS, Cover, Selection, evaluate_cover, select_member
from pacman_ros.committee.directory import (
    ARRAYS_NAME,
    MANIFEST_NAME,
    atomic_write,
    require_inside,
    sha256_bytes,
    sha256_file,
)
from pacman_ros.committee.manifest_fields import (
    SHORT,
    AliasFreeDumper,
    AliasFreeLoader,
    ManifestError,
    check_mapping,
    float_field,
    int_field,
    list_field,
    no_unknown_keys,
    quote,
    str_field,
    str_list_field,
    vector_field,
)
from pacman_ros.tasks.family import TASK_SPLITS

FORMAT = "pacman-committee/1"
INLINE_MAX_DIM = 16  # parameter vectors longer than this live in the sidecar .npz, not in the yaml
_SHA256 = re.compile(r"^[0-9a-f]{64}$")
_TOP_KEYS = {
    "format",
    "family",
    "norm",
    "epsilon",
    "k",
    "method",
    "seed",
    "param_dim",
    "coverage",
    "control_period_s",
    "arrays",
    "members",
    "tasks",
    "uncovered",
}
_MEMBER_KEYS = {
    "index",
    "name",
    "representative",
    "tasks",
    "checkpoint",
    "sha256",
    "onnx",
    "onnx_sha256",
    "grown_from",
    "grow_request",
}
# Each member file the manifest may name, with the field holding its sha256 (checked on load).
_MEMBER_FILES = (("checkpoint", "sha256"), ("onnx", "onnx_sha256"))
_TASK_KEYS = {"task_id", "split", "params"}


@dataclass
class MemberEntry:
    """One committee member: its representative, the task ids of its cluster and (once trained) its checkpoint."""

    index: int  # position in the committee, 0..K-1 (the member number published on /pacman/selection)
    name: str  # human-readable, unique within the committee, e.g. "member_0"
    representative: np.ndarray  # (d,) float64 centre of the member's epsilon-ball
    tasks: list[str]  # ids of the tasks within epsilon of the representative (clusters overlap)
    checkpoint: str | None = None  # path RELATIVE to the committee directory, e.g. members/member_0.safetensors
    sha256: str | None = None  # hex digest of the checkpoint file, checked on load when the file exists
    onnx: str | None = None  # the member as ONNX (pacman-export --onnx), RELATIVE path, e.g. members/member_0.onnx
    onnx_sha256: str | None = None  # hex digest of the ONNX file, checked on load when the file exists
    # A member added by growing the deployed committee (committee/growth.py): the member it was fine-tuned from
    # (listed before it) and the grow request that added it; None for a member from training or import.
    grown_from: int | None = None
    grow_request: str | None = None


@dataclass
class TaskEntry:
    """One task the cover was computed on."""

    task_id: str  # the family's task id
    params: np.ndarray  # (d,) float64 task parameters (or text embedding)
    split: str  # "train" or "test"


@dataclass
class Manifest:
    """The parsed, validated contents of a committee directory."""

    family: str  # task family registry name, e.g. "halfcheetah_vel"
    norm: str  # "linf" or "l2"
    epsilon: float  # cover radius
    method: str  # how the representatives were chosen: gia, gea, gradient, kmeans or manual
    seed: int  # seed given to the method
    members: list[MemberEntry]  # ordered by index
    tasks: list[TaskEntry]  # every task the memberships refer to
    uncovered: list[str]  # ids of tasks no member covers
    coverage: float  # fraction of ``tasks`` covered
    # Seconds per control step the members were trained at (their env's dt); None in a committee written before
    # the field, whose family then says (control_period.py).
    control_period_s: float | None = None
    # The sidecar file the yaml names (set by load_manifest; None: ARRAYS_NAME). Growth writes the other name, so
    # the yaml on disk keeps matching its own sidecar until the new yaml replaces it (committee/growth.py).
    arrays: str | None = None

    @property
    def k(self) -> int:
        """Number of members."""
        return len(self.members)

    @property
    def representatives(self) -> np.ndarray:
        """(K, d) array of the members' representatives."""
        return np.stack([m.representative for m in self.members])

    def select(self, theta: np.ndarray) -> Selection:
        """The member that serves a task with parameters ``theta`` (ValueError on a wrong dimension)."""
        return select_member(theta, self.representatives, self.epsilon, self.norm)  # type: ignore[arg-type]


# How a manifest's representatives may have been chosen: a cover method, or by hand.
MANIFEST_METHODS = (*METHODS, "manual")
# Where a manifest's task came from: a split of the family, or a task the deployed committee grew a member for.
GROWN_SPLIT = "grown"
MANIFEST_SPLITS = (*TASK_SPLITS, GROWN_SPLIT)


def member_name(index: int) -> str:
    """The default name of member ``index``."""
    return f"member_{index}"


def manifest_from_cover(cover: Cover, family: str, tasks: list[TaskEntry], method: str, seed: int) -> Manifest:
    """Turn a cover computed on ``tasks`` (same order) into a manifest without checkpoints.

    The cover is re-evaluated on the tasks' parameters; a cover computed on other tasks is a ValueError.
    """
    if not tasks:
        raise ValueError("tasks must not be empty")
    params = np.stack([np.asarray(t.params, dtype=np.float64).reshape(-1) for t in tasks])
    check = evaluate_cover(params, cover.representatives, cover.epsilon, cover.norm)
    if check.memberships != [sorted(m) for m in cover.memberships] or check.uncovered != sorted(cover.uncovered):
        raise ValueError("the cover was not computed on these tasks: its memberships do not match their parameters")
    ids = [t.task_id for t in tasks]
    manifest = Manifest(
        family=family,
        norm=check.norm,
        epsilon=check.epsilon,
        method=method,
        seed=seed,
        members=[
            MemberEntry(
                index=k,
                name=member_name(k),
                representative=check.representatives[k].copy(),
                tasks=[ids[i] for i in members],
            )
            for k, members in enumerate(check.memberships)
        ],
        tasks=[TaskEntry(t.task_id, np.asarray(t.params, dtype=np.float64).reshape(-1).copy(), t.split) for t in tasks],
        uncovered=[ids[i] for i in check.uncovered],
        coverage=check.coverage,
    )
    _validate(manifest, "<manifest_from_cover>")
    return manifest


def write_manifest(directory: str | Path, manifest: Manifest) -> Path:
    """Validate ``manifest`` and write it into ``directory`` atomically; returns the committee.yaml path.

    Nothing is written if the manifest is invalid. The sidecar (when needed) is written before the
    yaml that names it, so a reader never sees a yaml pointing at arrays it does not match.
    """
    directory = Path(directory)
    where = str(directory / MANIFEST_NAME)
    _validate(manifest, where)
    dim = manifest.members[0].representative.shape[0]
    inline = dim <= INLINE_MAX_DIM
    doc: dict[str, Any] = {
        "format": FORMAT,
        "family": manifest.family,
        "norm": manifest.norm,
        "epsilon": float(manifest.epsilon),
        "k": manifest.k,
        "method": manifest.method,
        "seed": int(manifest.seed),
        "param_dim": int(dim),
        "coverage": float(manifest.coverage),
    }
    if manifest.control_period_s is not None:
        doc["control_period_s"] = float(manifest.control_period_s)
    directory.mkdir(parents=True, exist_ok=True)
    if not inline:
        buf = io.BytesIO()
        np.savez(
            buf, representatives=manifest.representatives, task_params=np.stack([t.params for t in manifest.tasks])
        )
        data = buf.getvalue()
        arrays = manifest.arrays or ARRAYS_NAME
        atomic_write(directory / arrays, data)
        doc["arrays"] = {"file": arrays, "sha256": sha256_bytes(data)}
    doc["members"] = [_member_doc(m, inline) for m in manifest.members]
    doc["tasks"] = [
        {"task_id": t.task_id, "split": t.split, **({"params": _floats(t.params)} if inline else {})}
        for t in manifest.tasks
    ]
    doc["uncovered"] = list(manifest.uncovered)
    text = yaml.dump(doc, Dumper=AliasFreeDumper, sort_keys=False, default_flow_style=None, width=100)
    path = directory / MANIFEST_NAME
    atomic_write(path, text.encode())
    return path


def load_manifest(directory: str | Path, verify_files: bool = True) -> Manifest:
    """Read and validate a committee directory; ManifestError for anything malformed or inconsistent.

    ``verify_files=False`` skips comparing the member files with their sha256 (paths are still checked): for
    a training run resuming from its own resume state, which holds every member's weights and rewrites all
    the files, so a run killed between rewriting two of them still resumes."""
    directory = Path(directory)
    path = directory / MANIFEST_NAME
    where = str(path)
    if not path.is_file():
        raise ManifestError(f"{where}: no such file (expected a committee directory holding {MANIFEST_NAME})")
    try:
        loader = AliasFreeLoader(path.read_text())
        try:
            doc = loader.get_single_data()
        finally:
            loader.dispose()
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise ManifestError(f"{where}: not readable YAML: {err}") from None
    except ValueError as err:  # an integer of more than 4300 digits: Python refuses to convert it
        raise ManifestError(f"{where}: not readable YAML: {SHORT.repr(str(err))}") from None
    if not isinstance(doc, dict):
        raise ManifestError(f"{where}: expected a mapping at the top level; got {type(doc).__name__}")
    no_unknown_keys(doc, _TOP_KEYS, where, "top level")
    if loader.alias_found is not None:
        raise ManifestError(
            f"{where}: field '{loader.alias_found[0]}': expected no YAML anchors or aliases "
            f"(committee.yaml is written without them); found {loader.alias_found[1]}"
        )
    if doc.get("format") != FORMAT:
        raise ManifestError(f"{where}: field 'format': expected {FORMAT!r}; got {quote(doc.get('format'))}")
    k = int_field(doc, "k", where)
    dim = int_field(doc, "param_dim", where)
    if k < 1 or dim < 1:
        raise ManifestError(f"{where}: fields 'k' and 'param_dim' must be >= 1; got k={k}, param_dim={dim}")
    members_doc = list_field(doc, "members", where)
    tasks_doc = list_field(doc, "tasks", where)
    if len(members_doc) != k:
        raise ManifestError(f"{where}: field 'members': expected k={k} entries; got {len(members_doc)}")
    reps, task_params = _arrays(doc, directory, where, k, dim, len(tasks_doc))
    members = []
    for i, m in enumerate(members_doc):
        field = check_mapping(m, _MEMBER_KEYS, where, f"members[{i}]")
        rep = reps[i] if reps is not None else vector_field(m, "representative", where, field, dim)
        members.append(
            MemberEntry(
                index=int_field(m, "index", where, field),
                name=str_field(m, "name", where, field),
                representative=rep,
                tasks=str_list_field(m, "tasks", where, field),
                checkpoint=str_field(m, "checkpoint", where, field, optional=True),
                sha256=str_field(m, "sha256", where, field, optional=True),
                onnx=str_field(m, "onnx", where, field, optional=True),
                onnx_sha256=str_field(m, "onnx_sha256", where, field, optional=True),
                grown_from=int_field(m, "grown_from", where, field) if "grown_from" in m else None,
                grow_request=str_field(m, "grow_request", where, field, optional=True),
            )
        )
    tasks = []
    for i, t in enumerate(tasks_doc):
        field = check_mapping(t, _TASK_KEYS, where, f"tasks[{i}]")
        params = task_params[i] if task_params is not None else vector_field(t, "params", where, field, dim)
        tasks.append(TaskEntry(str_field(t, "task_id", where, field), params, str_field(t, "split", where, field)))
    manifest = Manifest(
        family=str_field(doc, "family", where),
        norm=str_field(doc, "norm", where),
        epsilon=float_field(doc, "epsilon", where),
        method=str_field(doc, "method", where),
        seed=int_field(doc, "seed", where),
        members=members,
        tasks=tasks,
        uncovered=str_list_field(doc, "uncovered", where),
        coverage=float_field(doc, "coverage", where),
        control_period_s=float_field(doc, "control_period_s", where) if "control_period_s" in doc else None,
        arrays=doc["arrays"]["file"] if "arrays" in doc else None,
    )
    _validate(manifest, where, directory, verify_files)
    return manifest


def _validate(m: Manifest, where: str, directory: Path | None = None, verify_files: bool = True) -> None:
    """Check a manifest's consistency; with ``directory`` (and ``verify_files``), also existing member files
    against their sha256."""

    def fail(field: str, expected: str, got: object) -> None:
        raise ManifestError(f"{where}: field '{field}': expected {expected}; got {quote(got)}")

    if not isinstance(m.family, str) or not m.family:
        fail("family", "a non-empty family name", m.family)
    if m.norm not in NORMS:
        fail("norm", f"one of {', '.join(NORMS)}", m.norm)
    if (
        isinstance(m.epsilon, bool)
        or not isinstance(m.epsilon, (int, float))
        or not math.isfinite(m.epsilon)
        or m.epsilon <= 0
    ):
        fail("epsilon", "a finite number > 0", m.epsilon)
    if m.method not in MANIFEST_METHODS:
        fail("method", f"one of {', '.join(MANIFEST_METHODS)}", m.method)
    if isinstance(m.seed, bool) or not isinstance(m.seed, int):
        fail("seed", "an integer", m.seed)
    if m.control_period_s is not None and not (math.isfinite(m.control_period_s) and m.control_period_s > 0):
        fail("control_period_s", "a finite number of seconds > 0", m.control_period_s)
    if m.arrays is not None and (not isinstance(m.arrays, str) or PurePosixPath(m.arrays).name != m.arrays):
        fail("arrays.file", "a file name in the committee directory", m.arrays)
    if not m.members:
        fail("members", "at least one member", m.members)
    if not m.tasks:
        fail("tasks", "at least one task", m.tasks)
    dim = np.asarray(m.members[0].representative).reshape(-1).shape[0]
    for i, mem in enumerate(m.members):
        field = f"members[{i}]"
        if mem.index != i:
            fail(f"{field}.index", f"{i} (members are listed in index order)", mem.index)
        rep = np.asarray(mem.representative)
        if rep.shape != (dim,) or not np.issubdtype(rep.dtype, np.number) or not np.all(np.isfinite(rep)):
            fail(f"{field}.representative", f"{dim} finite numbers (param_dim)", rep)
        if not isinstance(mem.name, str) or not mem.name:
            fail(f"{field}.name", "a non-empty name", mem.name)
        if mem.grown_from is not None and (
            isinstance(mem.grown_from, bool) or not isinstance(mem.grown_from, int) or not 0 <= mem.grown_from < i
        ):
            fail(f"{field}.grown_from", f"the index of a member listed before it (0..{i - 1})", mem.grown_from)
        if mem.grow_request is not None and (not isinstance(mem.grow_request, str) or not mem.grow_request):
            fail(f"{field}.grow_request", "a non-empty request id", mem.grow_request)
        for path_key, sha_key in _MEMBER_FILES:
            relative, digest = getattr(mem, path_key), getattr(mem, sha_key)
            if relative is not None:
                pure = PurePosixPath(relative)
                if not relative or pure.is_absolute() or ".." in pure.parts:
                    fail(f"{field}.{path_key}", "a path relative to the committee directory, inside it", relative)
                if directory is not None:
                    require_inside(directory / relative, directory, where, f"{field}.{path_key}")
            if digest is not None:
                if not isinstance(digest, str) or not _SHA256.match(digest):
                    fail(f"{field}.{sha_key}", "64 lowercase hex digits", digest)
                if relative is None:
                    fail(f"{field}.{path_key}", f"a {path_key} path, since {sha_key} is given", None)
            if verify_files and directory is not None and relative is not None and digest is not None:
                file = directory / relative
                actual = sha256_file(file) if file.is_file() else digest
                if actual != digest:
                    raise ManifestError(
                        f"{where}: field '{field}.{sha_key}': the manifest holds {digest}, the file {file} has "
                        f"{actual}: expected them equal (the file changed after the manifest was written, "
                        "or is corrupt)"
                    )
    names = [mem.name for mem in m.members]
    if len(set(names)) != len(names):
        fail("members[].name", "unique names", names)
    ids = [t.task_id for t in m.tasks]
    for i, t in enumerate(m.tasks):
        if not isinstance(t.task_id, str) or not t.task_id:
            fail(f"tasks[{i}].task_id", "a non-empty task id", t.task_id)
        if t.split not in MANIFEST_SPLITS:
            fail(f"tasks[{i}].split", f"one of {', '.join(MANIFEST_SPLITS)}", t.split)
        p = np.asarray(t.params)
        if p.shape != (dim,) or not np.issubdtype(p.dtype, np.number) or not np.all(np.isfinite(p)):
            fail(f"tasks[{i}].params", f"{dim} finite numbers (param_dim)", p)
    if len(set(ids)) != len(ids):
        fail("tasks[].task_id", "unique task ids", sorted({x for x in ids if ids.count(x) > 1}))
    known = set(ids)
    for i, mem in enumerate(m.members):
        unknown = [x for x in mem.tasks if x not in known]
        if unknown:
            fail(f"members[{i}].tasks", "ids listed under 'tasks'", unknown)
    unknown = [x for x in m.uncovered if x not in known]
    if unknown:
        fail("uncovered", "ids listed under 'tasks'", unknown)
    truth = evaluate_cover(np.stack([t.params for t in m.tasks]), m.representatives, m.epsilon, m.norm)  # type: ignore[arg-type]
    for i, mem in enumerate(m.members):
        expected = [ids[j] for j in truth.memberships[i]]
        if sorted(mem.tasks) != sorted(expected):
            fail(
                f"members[{i}].tasks",
                f"the tasks within epsilon of its representative {SHORT.repr(expected)}",
                mem.tasks,
            )
    expected_uncovered = [ids[j] for j in truth.uncovered]
    if sorted(m.uncovered) != sorted(expected_uncovered):
        fail("uncovered", f"the tasks no representative covers {SHORT.repr(expected_uncovered)}", m.uncovered)
    if (
        isinstance(m.coverage, bool)
        or not isinstance(m.coverage, (int, float))
        or not math.isclose(m.coverage, truth.coverage, abs_tol=1e-9)
    ):
        fail("coverage", f"{truth.coverage} (the covered fraction of tasks)", m.coverage)


def _arrays(
    doc: dict, directory: Path, where: str, k: int, dim: int, n: int
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Load the sidecar arrays named by the yaml, if any, checking their sha256 and shapes."""
    if "arrays" not in doc:
        if dim > INLINE_MAX_DIM:
            raise ManifestError(f"{where}: field 'arrays': expected for param_dim {dim} > {INLINE_MAX_DIM}; missing")
        return None, None
    ref = doc["arrays"]
    if not isinstance(ref, dict) or set(ref) != {"file", "sha256"}:
        raise ManifestError(f"{where}: field 'arrays': expected a mapping with 'file' and 'sha256'; got {quote(ref)}")
    name, digest = ref["file"], ref["sha256"]
    if not isinstance(name, str) or PurePosixPath(name).name != name or name in ("", ".", ".."):
        raise ManifestError(
            f"{where}: field 'arrays.file': expected a file name in the committee directory; got {quote(name)}"
        )
    if not isinstance(digest, str) or not _SHA256.match(digest):
        raise ManifestError(f"{where}: field 'arrays.sha256': expected 64 lowercase hex digits; got {quote(digest)}")
    file = directory / name
    require_inside(file, directory, where, "arrays.file")
    if not file.is_file():  # a FIFO would block the read, a device would never end
        raise ManifestError(f"{where}: field 'arrays.file': expected a regular file; {file} is not one")
    try:
        data = file.read_bytes()
    except OSError as err:
        raise ManifestError(f"{where}: field 'arrays.file': cannot read {file}: {err.strerror}") from None
    if sha256_bytes(data) != digest:
        raise ManifestError(f"{where}: field 'arrays.sha256': {file} does not match it (changed or corrupt)")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            reps, params = npz["representatives"], npz["task_params"]
    except (OSError, ValueError, KeyError) as err:
        raise ManifestError(f"{file}: expected arrays 'representatives' and 'task_params': {err}") from None
    for label, arr, shape in (("representatives", reps, (k, dim)), ("task_params", params, (n, dim))):
        if arr.shape != shape or not np.issubdtype(arr.dtype, np.floating) or not np.all(np.isfinite(arr)):
            raise ManifestError(
                f"{file}: array '{label}': expected finite floats of shape {shape}; got {arr.dtype} {arr.shape}"
            )
    return reps.astype(np.float64), params.astype(np.float64)


def _member_doc(m: MemberEntry, inline: bool) -> dict[str, Any]:
    out: dict[str, Any] = {"index": m.index, "name": m.name}
    if inline:
        out["representative"] = _floats(m.representative)
    out["tasks"] = list(m.tasks)
    if m.checkpoint is not None:
        out["checkpoint"] = m.checkpoint
    if m.sha256 is not None:
        out["sha256"] = m.sha256
    if m.onnx is not None:
        out["onnx"] = m.onnx
    if m.onnx_sha256 is not None:
        out["onnx_sha256"] = m.onnx_sha256
    if m.grown_from is not None:
        out["grown_from"] = m.grown_from
    if m.grow_request is not None:
        out["grow_request"] = m.grow_request
    return out


def _floats(x: np.ndarray) -> list[float]:
    """Plain Python floats: yaml writes them with repr, so they read back bit for bit."""
    return [float(v) for v in np.asarray(x, dtype=np.float64).reshape(-1)]
