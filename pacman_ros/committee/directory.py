"""The committee directory on disk: its file names, where each member's checkpoint lives, atomic writes
and hashes. The one owner of that layout; training, evaluation, the nodes and the tools all go through it.

    <committee>/committee.yaml                   the manifest (manifest.py reads and writes it)
    <committee>/params.npz                       parameter vectors too long for the yaml (sidecar)
    <committee>/members/member_<k>.safetensors   one checkpoint per member: the actor and its normaliser, all a
                                                 node reads
    <committee>/members/member_<k>.training.safetensors
                                                 its training state (critics, targets, temperature) for
                                                 fine-tuning and resuming; no node reads it (optional)
    <committee>/members/member_<k>.onnx          the same member as ONNX (pacman-export --onnx; optional)
    <committee>/training_log.csv                 one row per finished training episode
    <committee>/curves/member_<k>.png            learning curve per member
    <committee>/training.resume.safetensors      the whole training state for an exact resume (not for git:
                                                 it holds the replay buffers; .gitignore covers
                                                 *.resume.safetensors, and every member file of
                                                 experiments/runs/)
"""

from __future__ import annotations

import hashlib
import os
import uuid
from pathlib import Path
from typing import TYPE_CHECKING

from pacman_ros.committee.manifest_fields import ManifestError, quote

if TYPE_CHECKING:
    from pacman_ros.committee.manifest import MemberEntry

MANIFEST_NAME = "committee.yaml"
ARRAYS_NAME = "params.npz"
MEMBERS_DIR = "members"
LOG_NAME = "training_log.csv"
CURVES_DIR = "curves"
RESUME_NAME = "training.resume.safetensors"
ROBOT_CONTRACT_NAME = "robot_contract.yaml"  # what imported members say of the robot (policy/robot_contract.py)
CHECKPOINT_SUFFIX = ".safetensors"
TRAINING_STATE_SUFFIX = ".training.safetensors"


def member_checkpoint_name(index: int) -> str:
    """Where member ``index``'s checkpoint goes, relative to the committee directory (what the manifest stores)."""
    return f"{MEMBERS_DIR}/member_{index}{CHECKPOINT_SUFFIX}"


def training_state_path(checkpoint: str | Path) -> Path:
    """The training-state file beside a member checkpoint: member_0.safetensors -> member_0.training.safetensors."""
    checkpoint = Path(checkpoint)
    return checkpoint.with_name(f"{checkpoint.name.removesuffix(CHECKPOINT_SUFFIX)}{TRAINING_STATE_SUFFIX}")


def member_onnx_name(index: int) -> str:
    """Where member ``index``'s ONNX export goes, relative to the committee directory (beside its checkpoint)."""
    return f"{MEMBERS_DIR}/member_{index}.onnx"


def member_curve_path(directory: str | Path, index: int) -> Path:
    """The learning-curve plot of member ``index``."""
    return Path(directory) / CURVES_DIR / f"member_{index}.png"


def checkpoint_path(directory: str | Path, member: MemberEntry) -> Path:
    """Location of a member's checkpoint inside the committee directory.

    ManifestError if it has none, or if the path (symlinks followed) leads outside the directory.
    """
    return _member_file(directory, member, member.checkpoint, "checkpoint")


def onnx_path(directory: str | Path, member: MemberEntry) -> Path:
    """Location of a member's ONNX export inside the committee directory (ManifestError as checkpoint_path)."""
    return _member_file(directory, member, member.onnx, "onnx")


def _member_file(directory: str | Path, member: MemberEntry, relative: str | None, field: str) -> Path:
    if relative is None:
        raise ManifestError(f"member {member.index} ({member.name}) has no {field} yet")
    file = Path(directory) / relative
    require_inside(file, Path(directory), str(Path(directory) / MANIFEST_NAME), f"members[{member.index}].{field}")
    return file


def require_inside(file: Path, directory: Path, where: str, field: str) -> None:
    """Refuse ``file`` unless its real location (symlinks and '..' resolved) lies inside ``directory``."""
    try:
        real, root = file.resolve(), directory.resolve()
    except (OSError, RuntimeError, ValueError) as err:  # a symlink loop, a NUL byte in the path
        raise ManifestError(
            f"{where}: field '{field}': expected a file inside the committee directory; "
            f"{quote(str(file))} cannot be resolved: {err}"
        ) from None
    if not real.is_relative_to(root):
        raise ManifestError(
            f"{where}: field '{field}': expected a file inside the committee directory {root}; {file} leads to {real}"
        )


def sha256_bytes(data: bytes) -> str:
    """Hex sha256 of bytes already read, so a check hashes exactly what was parsed."""
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of a file, read in chunks so large checkpoints do not need to fit in memory."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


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
