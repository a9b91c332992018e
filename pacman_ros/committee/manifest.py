"""The committee manifest: one directory that says who the members are and which tasks each serves.

``committee.yaml`` is meant to be read by people, so parameter vectors of more than
``INLINE_MAX_DIM`` numbers (e.g. 3072-d text embeddings) go to a sidecar ``params.npz`` that the
yaml names together with its sha256. Everything is validated on load, including that the stored
memberships really follow from the stored representatives and epsilon: a manifest that lies is
refused, with the file, the field and what was expected.

Two rules keep a hostile file cheap to refuse: YAML anchors and aliases are refused (the writer never
emits them, and an alias is how a few hundred bytes expand to gigabytes), and every value a refusal
quotes is cut to a short summary of its type, size and first items.
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import re
import reprlib
import uuid
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

import numpy as np
import yaml

from pacman_ros.committee.cover import NORMS, Cover, Selection, evaluate_cover, select_member

MANIFEST_NAME = "committee.yaml"
ARRAYS_NAME = "params.npz"
FORMAT = "pacman-committee/1"
INLINE_MAX_DIM = 16  # parameter vectors longer than this live in the sidecar .npz, not in the yaml
SPLITS = ("train", "test")
_SHA256 = re.compile(r"^[0-9a-f]{64}$")
_TOP_KEYS = {"format", "family", "norm", "epsilon", "k", "method", "seed", "param_dim", "coverage",
             "arrays", "members", "tasks", "uncovered"}  # fmt: skip
_MEMBER_KEYS = {"index", "name", "representative", "tasks", "checkpoint", "sha256"}
_TASK_KEYS = {"task_id", "split", "params"}
_SHORT = reprlib.Repr()  # quotes bad values in refusals: a few items, two levels deep, long strings cut
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxdict = 2, 6, 6
_SHORT.maxstring, _SHORT.maxlong, _SHORT.maxother = 80, 40, 80


class ManifestError(ValueError):
    """A committee directory that cannot be used; the message names the file, the field and what was expected."""


@dataclass
class MemberEntry:
    """One committee member: its representative, the task ids of its cluster and (once trained) its checkpoint."""

    index: int  # position in the committee, 0..K-1 (the member number published on /pacman/selection)
    name: str  # human-readable, unique within the committee, e.g. "member_0"
    representative: np.ndarray  # (d,) float64 centre of the member's epsilon-ball
    tasks: list[str]  # ids of the tasks within epsilon of the representative (clusters overlap)
    checkpoint: str | None = None  # path RELATIVE to the committee directory, e.g. members/member_0.safetensors
    sha256: str | None = None  # hex digest of the checkpoint file, checked on load when the file exists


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


METHODS = ("gia", "gea", "gradient", "kmeans", "manual")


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
            MemberEntry(index=k, name=member_name(k), representative=check.representatives[k].copy(),
                        tasks=[ids[i] for i in members])  # fmt: skip
            for k, members in enumerate(check.memberships)
        ],
        tasks=[TaskEntry(t.task_id, np.asarray(t.params, dtype=np.float64).reshape(-1).copy(), t.split) for t in tasks],
        uncovered=[ids[i] for i in check.uncovered],
        coverage=check.coverage,
    )
    _validate(manifest, "<manifest_from_cover>")
    return manifest


def checkpoint_path(directory: str | Path, member: MemberEntry) -> Path:
    """Location of a member's checkpoint inside the committee directory.

    ManifestError if it has none, or if the path (symlinks followed) leads outside the directory.
    """
    if member.checkpoint is None:
        raise ManifestError(f"member {member.index} ({member.name}) has no checkpoint yet")
    file = Path(directory) / member.checkpoint
    _inside(file, Path(directory), str(Path(directory) / MANIFEST_NAME), f"members[{member.index}].checkpoint")
    return file


def _inside(file: Path, directory: Path, where: str, field: str) -> None:
    """Refuse ``file`` unless its real location (symlinks and '..' resolved) lies inside ``directory``."""
    try:
        real, root = file.resolve(), directory.resolve()
    except (OSError, RuntimeError, ValueError) as err:  # a symlink loop, a NUL byte in the path
        raise ManifestError(f"{where}: field '{field}': expected a file inside the committee directory; "
                            f"{_quote(str(file))} cannot be resolved: {err}") from None
    if not real.is_relative_to(root):
        raise ManifestError(
            f"{where}: field '{field}': expected a file inside the committee directory {root}; "
            f"{file} leads to {real}"
        )


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of a file, read in chunks so large checkpoints do not need to fit in memory."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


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
    directory.mkdir(parents=True, exist_ok=True)
    if not inline:
        buf = io.BytesIO()
        np.savez(buf, representatives=manifest.representatives, task_params=np.stack([t.params for t in manifest.tasks]))
        data = buf.getvalue()
        atomic_write(directory / ARRAYS_NAME, data)
        doc["arrays"] = {"file": ARRAYS_NAME, "sha256": hashlib.sha256(data).hexdigest()}
    doc["members"] = [_member_doc(m, inline) for m in manifest.members]
    doc["tasks"] = [
        {"task_id": t.task_id, "split": t.split, **({"params": _floats(t.params)} if inline else {})}
        for t in manifest.tasks
    ]
    doc["uncovered"] = list(manifest.uncovered)
    text = yaml.dump(doc, Dumper=_AliasFreeDumper, sort_keys=False, default_flow_style=None, width=100)
    path = directory / MANIFEST_NAME
    atomic_write(path, text.encode())
    return path


def load_manifest(directory: str | Path) -> Manifest:
    """Read and validate a committee directory; ManifestError for anything malformed or inconsistent."""
    directory = Path(directory)
    path = directory / MANIFEST_NAME
    where = str(path)
    if not path.is_file():
        raise ManifestError(f"{where}: no such file (expected a committee directory holding {MANIFEST_NAME})")
    try:
        loader = _AliasFreeLoader(path.read_text())
        try:
            doc = loader.get_single_data()
        finally:
            loader.dispose()
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise ManifestError(f"{where}: not readable YAML: {err}") from None
    except ValueError as err:  # an integer of more than 4300 digits: Python refuses to convert it
        raise ManifestError(f"{where}: not readable YAML: {_SHORT.repr(str(err))}") from None
    if not isinstance(doc, dict):
        raise ManifestError(f"{where}: expected a mapping at the top level; got {type(doc).__name__}")
    _no_unknown_keys(doc, _TOP_KEYS, where, "top level")
    if loader.alias_found is not None:
        raise ManifestError(f"{where}: field '{loader.alias_found[0]}': expected no YAML anchors or aliases "
                            f"(committee.yaml is written without them); found {loader.alias_found[1]}")
    if doc.get("format") != FORMAT:
        raise ManifestError(f"{where}: field 'format': expected {FORMAT!r}; got {_quote(doc.get('format'))}")
    k = _int(doc, "k", where)
    dim = _int(doc, "param_dim", where)
    if k < 1 or dim < 1:
        raise ManifestError(f"{where}: fields 'k' and 'param_dim' must be >= 1; got k={k}, param_dim={dim}")
    members_doc = _list(doc, "members", where)
    tasks_doc = _list(doc, "tasks", where)
    if len(members_doc) != k:
        raise ManifestError(f"{where}: field 'members': expected k={k} entries; got {len(members_doc)}")
    reps, task_params = _arrays(doc, directory, where, k, dim, len(tasks_doc))
    members = []
    for i, m in enumerate(members_doc):
        field = _mapping(m, _MEMBER_KEYS, where, f"members[{i}]")
        rep = reps[i] if reps is not None else _vector(m, "representative", where, field, dim)
        members.append(MemberEntry(
            index=_int(m, "index", where, field),
            name=_str(m, "name", where, field),
            representative=rep,
            tasks=_str_list(m, "tasks", where, field),
            checkpoint=_str(m, "checkpoint", where, field, optional=True),
            sha256=_str(m, "sha256", where, field, optional=True),
        ))  # fmt: skip
    tasks = []
    for i, t in enumerate(tasks_doc):
        field = _mapping(t, _TASK_KEYS, where, f"tasks[{i}]")
        params = task_params[i] if task_params is not None else _vector(t, "params", where, field, dim)
        tasks.append(TaskEntry(_str(t, "task_id", where, field), params, _str(t, "split", where, field)))
    manifest = Manifest(
        family=_str(doc, "family", where),
        norm=_str(doc, "norm", where),
        epsilon=_float(doc, "epsilon", where),
        method=_str(doc, "method", where),
        seed=_int(doc, "seed", where),
        members=members,
        tasks=tasks,
        uncovered=_str_list(doc, "uncovered", where),
        coverage=_float(doc, "coverage", where),
    )
    _validate(manifest, where, directory)
    return manifest


def _validate(m: Manifest, where: str, directory: Path | None = None) -> None:
    """Check a manifest's consistency; with ``directory``, also existing checkpoints against their sha256."""

    def fail(field: str, expected: str, got: object) -> None:
        raise ManifestError(f"{where}: field '{field}': expected {expected}; got {_quote(got)}")

    if not isinstance(m.family, str) or not m.family:
        fail("family", "a non-empty family name", m.family)
    if m.norm not in NORMS:
        fail("norm", f"one of {', '.join(NORMS)}", m.norm)
    if isinstance(m.epsilon, bool) or not isinstance(m.epsilon, (int, float)) or not math.isfinite(m.epsilon) \
            or m.epsilon <= 0:  # fmt: skip
        fail("epsilon", "a finite number > 0", m.epsilon)
    if m.method not in METHODS:
        fail("method", f"one of {', '.join(METHODS)}", m.method)
    if isinstance(m.seed, bool) or not isinstance(m.seed, int):
        fail("seed", "an integer", m.seed)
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
        if mem.checkpoint is not None:
            pure = PurePosixPath(mem.checkpoint)
            if not mem.checkpoint or pure.is_absolute() or ".." in pure.parts:
                fail(f"{field}.checkpoint", "a path relative to the committee directory, inside it", mem.checkpoint)
            if directory is not None:
                _inside(directory / mem.checkpoint, directory, where, f"{field}.checkpoint")
        if mem.sha256 is not None:
            if not isinstance(mem.sha256, str) or not _SHA256.match(mem.sha256):
                fail(f"{field}.sha256", "64 lowercase hex digits", mem.sha256)
            if mem.checkpoint is None:
                fail(f"{field}.checkpoint", "a checkpoint path, since sha256 is given", None)
        if directory is not None and mem.checkpoint is not None and mem.sha256 is not None:
            file = directory / mem.checkpoint
            if file.is_file() and sha256_file(file) != mem.sha256:
                fail(f"{field}.sha256", f"the sha256 of {file} ({sha256_file(file)})", mem.sha256)
    names = [mem.name for mem in m.members]
    if len(set(names)) != len(names):
        fail("members[].name", "unique names", names)
    ids = [t.task_id for t in m.tasks]
    for i, t in enumerate(m.tasks):
        if not isinstance(t.task_id, str) or not t.task_id:
            fail(f"tasks[{i}].task_id", "a non-empty task id", t.task_id)
        if t.split not in SPLITS:
            fail(f"tasks[{i}].split", f"one of {', '.join(SPLITS)}", t.split)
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
            fail(f"members[{i}].tasks", f"the tasks within epsilon of its representative {_SHORT.repr(expected)}",
                 mem.tasks)
    expected_uncovered = [ids[j] for j in truth.uncovered]
    if sorted(m.uncovered) != sorted(expected_uncovered):
        fail("uncovered", f"the tasks no representative covers {_SHORT.repr(expected_uncovered)}", m.uncovered)
    if isinstance(m.coverage, bool) or not isinstance(m.coverage, (int, float)) \
            or not math.isclose(m.coverage, truth.coverage, abs_tol=1e-9):  # fmt: skip
        fail("coverage", f"{truth.coverage} (the covered fraction of tasks)", m.coverage)


def _arrays(doc: dict, directory: Path, where: str, k: int, dim: int, n: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Load the sidecar arrays named by the yaml, if any, checking their sha256 and shapes."""
    if "arrays" not in doc:
        if dim > INLINE_MAX_DIM:
            raise ManifestError(f"{where}: field 'arrays': expected for param_dim {dim} > {INLINE_MAX_DIM}; missing")
        return None, None
    ref = doc["arrays"]
    if not isinstance(ref, dict) or set(ref) != {"file", "sha256"}:
        raise ManifestError(f"{where}: field 'arrays': expected a mapping with 'file' and 'sha256'; "
                            f"got {_quote(ref)}")
    name, digest = ref["file"], ref["sha256"]
    if not isinstance(name, str) or PurePosixPath(name).name != name or name in ("", ".", ".."):
        raise ManifestError(f"{where}: field 'arrays.file': expected a file name in the committee directory; "
                            f"got {_quote(name)}")
    if not isinstance(digest, str) or not _SHA256.match(digest):
        raise ManifestError(f"{where}: field 'arrays.sha256': expected 64 lowercase hex digits; got {_quote(digest)}")
    file = directory / name
    _inside(file, directory, where, "arrays.file")
    if not file.is_file():  # a FIFO would block the read, a device would never end
        raise ManifestError(f"{where}: field 'arrays.file': expected a regular file; {file} is not one")
    try:
        data = file.read_bytes()
    except OSError as err:
        raise ManifestError(f"{where}: field 'arrays.file': cannot read {file}: {err.strerror}") from None
    if hashlib.sha256(data).hexdigest() != digest:
        raise ManifestError(f"{where}: field 'arrays.sha256': {file} does not match it (changed or corrupt)")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            reps, params = npz["representatives"], npz["task_params"]
    except (OSError, ValueError, KeyError) as err:
        raise ManifestError(f"{file}: expected arrays 'representatives' and 'task_params': {err}") from None
    for label, arr, shape in (("representatives", reps, (k, dim)), ("task_params", params, (n, dim))):
        if arr.shape != shape or not np.issubdtype(arr.dtype, np.floating) or not np.all(np.isfinite(arr)):
            raise ManifestError(f"{file}: array '{label}': expected finite floats of shape {shape}; got {arr.dtype} {arr.shape}")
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
    return out


def _floats(x: np.ndarray) -> list[float]:
    """Plain Python floats: yaml writes them with repr, so they read back bit for bit."""
    return [float(v) for v in np.asarray(x, dtype=np.float64).reshape(-1)]


def atomic_write(path: Path, data: bytes) -> None:
    """Write to a temporary file in the same directory, then rename: readers see old or new, never half."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex}.tmp")  # open("xb") keeps the umask
    try:
        with open(tmp, "xb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _mapping(x: object, allowed: set[str], where: str, field: str) -> str:
    """Check that a list entry is a mapping with known keys only; returns ``field`` for later messages."""
    if not isinstance(x, dict):
        raise ManifestError(f"{where}: field '{field}': expected a mapping; got {type(x).__name__}")
    _no_unknown_keys(x, allowed, where, field)
    return field


def _no_unknown_keys(d: dict, allowed: set[str], where: str, field: str) -> None:
    unknown = sorted(str(x)[:_SHORT.maxstring] for x in set(d) - allowed)
    if unknown:
        raise ManifestError(f"{where}: {field}: unknown field(s) {_SHORT.repr(unknown)}; "
                            f"expected only {sorted(allowed)}")


def _name(field: str | None, key: str) -> str:
    """Dotted name of a field for error messages, e.g. members[2].checkpoint."""
    return f"{field}.{key}" if field else key


def _get(d: dict, key: str, where: str, field: str | None, optional: bool = False) -> Any:
    if key not in d or d[key] is None:
        if optional:
            return None
        raise ManifestError(f"{where}: field '{_name(field, key)}': missing")
    return d[key]


def _int(d: dict, key: str, where: str, field: str | None = None) -> int:
    v = _get(d, key, where, field)
    if isinstance(v, bool) or not isinstance(v, int):
        raise ManifestError(f"{where}: field '{_name(field, key)}': expected an integer; got {_quote(v)}")
    return v


def _float(d: dict, key: str, where: str, field: str | None = None) -> float:
    v = _get(d, key, where, field)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ManifestError(f"{where}: field '{_name(field, key)}': expected a number; got {_quote(v)}")
    try:
        return float(v)
    except OverflowError:  # YAML reads 1 followed by 400 zeros as an int that no float can hold
        raise ManifestError(f"{where}: field '{_name(field, key)}': expected a number within float64 range; "
                            f"got {_quote(v)}") from None


def _str(d: dict, key: str, where: str, field: str | None = None, optional: bool = False) -> Any:
    v = _get(d, key, where, field, optional)
    if v is not None and not isinstance(v, str):
        raise ManifestError(f"{where}: field '{_name(field, key)}': expected a string; got {_quote(v)}")
    return v


def _str_list(d: dict, key: str, where: str, field: str | None = None) -> list[str]:
    v = d.get(key, [])
    if v is None:
        v = []
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise ManifestError(f"{where}: field '{_name(field, key)}': expected a list of task ids; got {_quote(v)}")
    return list(v)


def _list(d: dict, key: str, where: str) -> list:
    v = _get(d, key, where, None)
    if not isinstance(v, list):
        raise ManifestError(f"{where}: field '{key}': expected a list; got {type(v).__name__}")
    return v


def _vector(d: dict, key: str, where: str, field: str, dim: int) -> np.ndarray:
    v = _get(d, key, where, field)
    ok = isinstance(v, list) and len(v) == dim and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
    try:
        arr = np.asarray(v, dtype=np.float64) if ok else None
    except OverflowError:  # an integer beyond float64 range
        arr = None
    if arr is None or not np.all(np.isfinite(arr)):
        raise ManifestError(f"{where}: field '{field}.{key}': expected a list of {dim} finite numbers (param_dim); "
                            f"got {_quote(v)}")
    return arr


def _quote(v: object) -> str:
    """A bad value as a refusal shows it: type, size and the first few items, never longer than a line.

    repr() grows with its input: a list of a million ids, an integer of 400 digits.
    """
    if isinstance(v, np.ndarray):
        return f"an array of shape {v.shape}, dtype {v.dtype}"
    size = f" of {len(v)} item(s)" if isinstance(v, (list, dict)) else ""
    return f"{type(v).__name__}{size} {_SHORT.repr(v)}"


class _AliasFreeLoader(yaml.SafeLoader):
    """A SafeLoader that never follows an alias: the first anchor or alias is recorded, with where it is,
    and each alias is read as null, so nothing can expand while the rest of the file is checked.

    load_manifest refuses a file that had one (after the top-level field check, which names unknown
    fields first). Recording instead of raising at once lets the refusal name the field it sits in.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.alias_found: tuple[str, str] | None = None  # (dotted field, "alias *a at line 3, column 9")
        self._path: list[str] = []

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node:
        if parent is not None:
            key = index.value if isinstance(index, yaml.ScalarNode) else "<key>"
            self._path.append(f"[{index}]" if isinstance(index, int) else f".{key[:_SHORT.maxstring]}")
        try:
            event = self.peek_event()
            if isinstance(event, yaml.AliasEvent) or event.anchor is not None:
                if self.alias_found is None:
                    what = "alias *" if isinstance(event, yaml.AliasEvent) else "anchor &"
                    mark = event.start_mark
                    self.alias_found = ("".join(self._path).lstrip(".") or "<document>",
                                        f"{what}{event.anchor[:_SHORT.maxstring]} at line {mark.line + 1}, "
                                        f"column {mark.column + 1}")
                if isinstance(event, yaml.AliasEvent):
                    self.get_event()
                    return yaml.ScalarNode("tag:yaml.org,2002:null", "", event.start_mark, event.end_mark)
            return super().compose_node(parent, index)
        finally:
            if parent is not None:
                self._path.pop()


class _AliasFreeDumper(yaml.SafeDumper):
    """SafeDumper that writes a shared object twice rather than as an anchor and alias (which the loader refuses)."""

    def ignore_aliases(self, data: object) -> bool:
        return True
