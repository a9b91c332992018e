"""Growing a deployed committee: a member fine-tuned for a task outside every epsilon-ball joins as member K.

The grow worker (tools/grow_worker.py) trains the candidate in ``<committee>/growth/<request_id>/`` and, when it
beats the member serving the task now, ``add_member`` copies it into the committee. A running graph may read
the directory at any moment, and the worker may be killed at any moment, so every file is written atomically
and the new member's files go in before the manifest that names them: a reader sees the old K members or the
new K + 1, never a manifest naming a file that is not there yet. ``remove_member`` is the undo, for grown
members only. No torch here: the nodes read grown committees too.
"""

from __future__ import annotations

import fcntl
import os
import re
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np

from pacman_ros.committee.cover import evaluate_cover
from pacman_ros.committee.directory import (
    ARRAYS_NAME,
    MANIFEST_NAME,
    MEMBERS_DIR,
    atomic_write,
    member_checkpoint_name,
    sha256_bytes,
    training_state_path,
)
from pacman_ros.committee.manifest import (
    GROWN_SPLIT,
    Manifest,
    MemberEntry,
    TaskEntry,
    load_manifest,
    member_name,
    write_manifest,
)

GROWTH_DIR = "growth"  # <committee>/growth/<request_id>/: a grow request's staging, never read by a node
PREVIOUS_MANIFEST_NAME = "committee.previous.yaml"  # the manifest before the last add or remove, byte for byte
GROWN_ARRAYS_NAME = "params.grown.npz"  # the sidecar's other name: growth alternates the two (Manifest.arrays)
_REQUEST_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,127}$")  # one path component, no hidden or '..' name


class GrowthError(Exception):
    """A grow request or an undo that cannot be carried out; the one-line message names the key or file."""


def check_writable(directory: str | Path) -> None:
    """Refuse a committee directory (or its members/) that is read-only, before any training is spent on it.

    Write permission for this process is not enough: a directory with no write bit for anyone says the
    committee is not to change, and root, who could write it anyway, is refused too."""
    directory = Path(directory)
    if not directory.is_dir():
        raise GrowthError(f"{directory}: not a committee directory (no such directory)")
    for path in (directory, directory / MEMBERS_DIR):
        if path.is_dir() and (not os.access(path, os.W_OK) or not stat.S_IMODE(path.stat().st_mode) & 0o222):
            raise GrowthError(f"{path}: the committee directory is read-only: growing the committee writes there")


def staging_dir(directory: str | Path, request_id: str) -> Path:
    """Where grow request ``request_id`` stages its candidate (GrowthError unless the id is one plain name)."""
    if not isinstance(request_id, str) or not _REQUEST_ID.match(request_id):
        raise GrowthError(
            f"request id {request_id!r}: expected 1-128 letters, digits, '.', '_' or '-', not starting with '.', "
            "'_' or '-' (it names a folder)"
        )
    return Path(directory) / GROWTH_DIR / request_id


def grown_params(manifest: Manifest) -> list[np.ndarray]:
    """The representatives of the grown members: the tasks the committee already grew for."""
    return [m.representative.copy() for m in manifest.members if m.grown_from is not None]


def add_member(
    directory: str | Path,
    staged_checkpoint: Path,
    representative: np.ndarray,
    task_id: str,
    grown_from: int,
    request_id: str,
) -> int:
    """Add the staged candidate (checkpoint, and its training state where one lies beside it) as member K, the
    old member count, serving ``task_id`` at ``representative``; returns K.

    The caller has validated the checkpoint (the worker loaded it for the gate). The task joins the manifest's
    tasks (split "grown") unless it is there already, and every membership, the uncovered tasks and the coverage
    are recomputed, as load_manifest checks them. Write order: the member files, committee.previous.yaml, then
    the manifest (its sidecar, under the name the old yaml does not use, just before it)."""
    directory = Path(directory)
    check_writable(directory)
    with _locked(directory):
        manifest = load_manifest(directory)
        k = manifest.k
        rep = np.asarray(representative, dtype=np.float64).reshape(-1)
        dim = manifest.members[0].representative.shape[0]
        if rep.shape != (dim,) or not np.all(np.isfinite(rep)):
            raise GrowthError(f"representative: expected {dim} finite numbers (param_dim); got shape {rep.shape}")
        if isinstance(grown_from, bool) or not isinstance(grown_from, int) or not 0 <= grown_from < k:
            raise GrowthError(f"grown_from: expected a member index in 0..{k - 1}; got {grown_from!r}")
        staging_dir(directory, request_id)  # the same rule for the id as for its folder
        tasks = list(manifest.tasks)
        known = next((t for t in tasks if t.task_id == task_id), None)
        if known is None:
            tasks.append(TaskEntry(task_id, rep.copy(), GROWN_SPLIT))
        elif not np.array_equal(known.params, rep):
            raise GrowthError(f"task_id {task_id!r}: the manifest lists it with other params {known.params.tolist()}")
        relative = member_checkpoint_name(k)
        target = directory / relative
        state, staged_state = training_state_path(target), training_state_path(staged_checkpoint)
        taken = {directory / p for m in manifest.members for p in (m.checkpoint, m.onnx) if p is not None}
        if target in taken or state in taken:
            raise GrowthError(f"{target}: another member's file has this name already; the new member needs it")
        data = Path(staged_checkpoint).read_bytes()
        target.parent.mkdir(exist_ok=True)
        atomic_write(target, data)
        if staged_state.is_file():
            atomic_write(state, staged_state.read_bytes())  # the same bytes: still bound to the member's sha256
        else:
            state.unlink(missing_ok=True)  # a removed member's state would describe other weights
        member = MemberEntry(
            k, member_name(k), rep, [], relative, sha256_bytes(data), grown_from=grown_from, grow_request=request_id
        )
        _commit(directory, manifest, [*manifest.members, member], tasks)
    return k


def remove_member(directory: str | Path, index: int) -> None:
    """Undo a growth: drop member ``index``, which must be the last member and a grown one (a member from
    training is never removed), with the task it was grown for; then delete its files."""
    directory = Path(directory)
    check_writable(directory)
    with _locked(directory):
        manifest = load_manifest(directory)
        last = manifest.k - 1
        if index != last:
            raise GrowthError(f"members[{index}]: only the last member ({last}) can be removed, the newest growth")
        member = manifest.members[index]
        if member.grown_from is None:
            raise GrowthError(f"members[{index}].grown_from: not set; a member from training is never removed")
        tasks = [
            t
            for t in manifest.tasks
            if not (t.split == GROWN_SPLIT and np.array_equal(t.params, member.representative))
        ]
        _commit(directory, manifest, manifest.members[:-1], tasks)
        for relative in (member.checkpoint, member.onnx):
            if relative is not None:
                (directory / relative).unlink(missing_ok=True)
        if member.checkpoint is not None:
            training_state_path(directory / member.checkpoint).unlink(missing_ok=True)


def _commit(directory: Path, old: Manifest, members: list[MemberEntry], tasks: list[TaskEntry]) -> None:
    """Save the manifest on disk as committee.previous.yaml, then write the new one, its memberships recomputed.

    A sidecar goes under the name the old yaml does not use: overwriting the old one would leave the yaml on
    disk naming arrays of another hash until the new yaml replaces it."""
    ids = [t.task_id for t in tasks]
    cover = evaluate_cover(
        np.stack([t.params for t in tasks]),
        np.stack([m.representative for m in members]),
        old.epsilon,
        old.norm,  # type: ignore[arg-type]
    )
    new = replace(
        old,
        members=[replace(m, tasks=[ids[i] for i in cover.memberships[j]]) for j, m in enumerate(members)],
        tasks=tasks,
        uncovered=[ids[i] for i in cover.uncovered],
        coverage=cover.coverage,
        arrays=None if old.arrays is None else GROWN_ARRAYS_NAME if old.arrays == ARRAYS_NAME else ARRAYS_NAME,
    )
    atomic_write(directory / PREVIOUS_MANIFEST_NAME, (directory / MANIFEST_NAME).read_bytes())
    write_manifest(directory, new)


@contextmanager
def _locked(directory: Path) -> Iterator[None]:
    """One add or remove at a time per committee (two grow workers may finish together): an flock on the
    directory itself, so the lock writes nothing into it."""
    fd = os.open(directory, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)
