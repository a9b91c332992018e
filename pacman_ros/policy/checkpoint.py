"""Member checkpoints: safetensors weights plus JSON metadata, validated before anything runs.

One file per committee member. The safetensors header's "__metadata__" has one key,
"pacman_checkpoint" (one key keeps the file bytes deterministic), a JSON object with
  format  "pacman-policy/2"
  meta    CheckpointMeta (family, dimensions, architecture, normalisation statistics,
          action bounds, steps trained)
  sha256  content_sha256: the canonical JSON of meta as stored, then every tensor (name, dtype, shape,
          bytes). A flipped bit in the weights or in the metadata (a bound, a normalisation statistic)
          that still parses is refused. "pacman-policy/1" hashed the tensors only and is refused.
Tensors (float32, weights laid out (in, out) so a layer is x @ W + b):
  actor.hidden.{i}.weight/bias, actor.mean.weight/bias, actor.log_std.weight/bias
That is all a node runs. What fine-tuning and resuming need besides (train.critic.{q}.{i}, train.target.{q}.{i},
train.log_alpha, and for layer-normalised critics the gain and shift of each hidden layer, train.critic.{q}.{i}.norm)
goes in a training-state file beside the member (committee/directory.py names it), format
"pacman-training-state/1": the same safetensors layout, its header key "pacman_training_state" holding
member_sha256 (the sha256 of the member file it belongs to) and sha256 (content_sha256 of that binding and of
its tensors). No node reads it, so a robot copies only the member files. Member files written before the split
hold the train.* tensors themselves; they still load everywhere (read_training_tensors takes them from there).
Loading reads the bytes once (so the sha256 is of exactly what was parsed), checks every field
against every tensor shape and never unpickles anything.
"""

from __future__ import annotations

import hashlib
import json
import math
import stat
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
from safetensors.numpy import load as st_load
from safetensors.numpy import save as st_save

from pacman_ros.committee.directory import atomic_write, sha256_bytes, training_state_path

FORMAT = "pacman-policy/2"
OLD_FORMAT = "pacman-policy/1"  # its hash did not cover the metadata: refused with a message saying so
METADATA_KEY = "pacman_checkpoint"
TRAINING_FORMAT = "pacman-training-state/1"
TRAINING_KEY = "pacman_training_state"
TRAINING_PREFIX = "train."  # the names of the training-state tensors
ACTIVATION = "relu"
MAX_CHECKPOINT_BYTES = 1 << 30  # 1 GiB: far above any member (a 256x256 member with critics is 1.5 MB)
MAX_HEADER_BYTES = 100_000_000  # safetensors' own limit on the JSON header


class CheckpointError(ValueError):
    """A checkpoint that is missing, empty, truncated, corrupt, wrong-shaped or lies about itself."""


@dataclass(frozen=True)
class CheckpointMeta:
    """Everything needed to run a member without the code that trained it."""

    family: str  # task family registry name, e.g. "halfcheetah_vel"
    obs_dim: int  # environment observation size
    act_dim: int  # action size
    param_dim: int  # task parameter size (appended to the observation)
    hidden: tuple[int, ...]  # actor/critic hidden layer widths
    steps: int  # env steps this member has trained for
    obs_mean: tuple[float, ...]  # observation normalisation: (obs - mean) / std
    obs_std: tuple[float, ...]
    param_mean: tuple[float, ...]  # task parameter normalisation: (params - mean) / std
    param_std: tuple[float, ...]
    action_low: tuple[float, ...]  # action bounds the tanh output is scaled to
    action_high: tuple[float, ...]
    activation: str = ACTIVATION  # hidden-layer activation (only "relu" is implemented)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, raw: object, where: str) -> CheckpointMeta:
        """Validate a parsed JSON object; every problem is a CheckpointError naming the field."""
        if not isinstance(raw, dict):
            raise CheckpointError(f"{where}: metadata 'meta' must be a JSON object, got {type(raw).__name__}")
        names = {f.name for f in fields(cls)}
        if set(raw) != names:
            missing, extra = sorted(names - set(raw)), sorted(set(raw) - names)
            raise CheckpointError(f"{where}: metadata fields wrong (missing {missing}, unexpected {extra})")

        def integer(name: str, minimum: int) -> int:
            v = raw[name]
            if not isinstance(v, int) or isinstance(v, bool) or v < minimum:
                raise CheckpointError(f"{where}: meta.{name} must be an integer >= {minimum}, got {v!r}")
            return v

        def floats(name: str, length: int) -> tuple[float, ...]:
            v = raw[name]
            if (
                not isinstance(v, list)
                or len(v) != length
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)
            ):
                raise CheckpointError(f"{where}: meta.{name} must be a list of {length} finite numbers")
            return tuple(float(x) for x in v)

        if not isinstance(raw["family"], str) or not raw["family"]:
            raise CheckpointError(f"{where}: meta.family must be a non-empty string, got {raw['family']!r}")
        if raw["activation"] != ACTIVATION:
            raise CheckpointError(f"{where}: meta.activation must be {ACTIVATION!r}, got {raw['activation']!r}")
        hidden = raw["hidden"]
        if (
            not isinstance(hidden, list)
            or not hidden
            or not all(isinstance(h, int) and not isinstance(h, bool) and h > 0 for h in hidden)
        ):
            raise CheckpointError(f"{where}: meta.hidden must be a non-empty list of positive integers, got {hidden!r}")
        obs_dim, act_dim, param_dim = integer("obs_dim", 1), integer("act_dim", 1), integer("param_dim", 0)
        meta = cls(
            family=raw["family"],
            obs_dim=obs_dim,
            act_dim=act_dim,
            param_dim=param_dim,
            hidden=tuple(hidden),
            steps=integer("steps", 0),
            obs_mean=floats("obs_mean", obs_dim),
            obs_std=floats("obs_std", obs_dim),
            param_mean=floats("param_mean", param_dim),
            param_std=floats("param_std", param_dim),
            action_low=floats("action_low", act_dim),
            action_high=floats("action_high", act_dim),
        )
        meta.check(where)
        return meta

    def check(self, where: str) -> None:
        """Cross-field checks shared by writing and reading."""
        if min(self.obs_std, default=1.0) <= 0 or min(self.param_std, default=1.0) <= 0:
            raise CheckpointError(f"{where}: normalisation std must be > 0")
        if not all(lo < hi for lo, hi in zip(self.action_low, self.action_high)):
            raise CheckpointError(f"{where}: action_low must be < action_high in every dimension")


def actor_shapes(meta: CheckpointMeta) -> dict[str, tuple[int, ...]]:
    """The tensors every checkpoint must hold, with their shapes."""
    shapes: dict[str, tuple[int, ...]] = {}
    sizes = (meta.obs_dim + meta.param_dim, *meta.hidden)
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        shapes[f"actor.hidden.{i}.weight"], shapes[f"actor.hidden.{i}.bias"] = (a, b), (b,)
    for head in ("mean", "log_std"):
        shapes[f"actor.{head}.weight"], shapes[f"actor.{head}.bias"] = (meta.hidden[-1], meta.act_dim), (meta.act_dim,)
    return shapes


def critic_layer_norm(tensors: Mapping[str, object]) -> bool:
    """Whether a checkpoint's training state holds layer-normalised critics (their gains are stored)."""
    return "train.critic.0.0.norm.weight" in tensors


def training_shapes(meta: CheckpointMeta, layer_norm: bool = False) -> dict[str, tuple[int, ...]]:
    """The optional train.* tensors (twin critic, its target copy, log alpha) for resuming."""
    shapes: dict[str, tuple[int, ...]] = {"train.log_alpha": (1,)}
    sizes = (meta.obs_dim + meta.param_dim + meta.act_dim, *meta.hidden, 1)
    for net in ("critic", "target"):
        for q in (0, 1):
            for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
                shapes[f"train.{net}.{q}.{i}.weight"], shapes[f"train.{net}.{q}.{i}.bias"] = (a, b), (b,)
                if layer_norm and i < len(meta.hidden):
                    shapes[f"train.{net}.{q}.{i}.norm.weight"] = shapes[f"train.{net}.{q}.{i}.norm.bias"] = (b,)
    return shapes


def content_sha256(meta: Mapping, tensors: Mapping[str, np.ndarray]) -> str:
    """The stored "sha256": canonical JSON of the meta object, then every tensor sorted by name.

    The loader hashes the meta dict parsed from the file (not CheckpointMeta re-serialised), so any
    change to a stored value is caught, while key order and whitespace in the header do not matter.
    """
    digest = hashlib.sha256(json.dumps(meta, sort_keys=True, allow_nan=False, separators=(",", ":")).encode())
    for name in sorted(tensors):
        t = np.ascontiguousarray(tensors[name])
        digest.update(f"{name}:{t.dtype.str}:{t.shape};".encode())
        digest.update(t.tobytes())
    return digest.hexdigest()


def _check_tensors(meta: CheckpointMeta, tensors: Mapping[str, np.ndarray], where: str) -> None:
    expected = actor_shapes(meta)
    if any(n.startswith(TRAINING_PREFIX) for n in tensors):  # a member file from before the split
        expected |= training_shapes(meta, critic_layer_norm(tensors))
    _check_shapes(meta, expected, tensors, where)


def _check_shapes(
    meta: CheckpointMeta, expected: Mapping[str, tuple[int, ...]], tensors: Mapping[str, np.ndarray], where: str
) -> None:
    """Exactly the ``expected`` tensors, each float32, finite and of its shape."""
    missing = sorted(set(expected) - set(tensors))
    extra = sorted(set(tensors) - set(expected))
    if missing or extra:
        raise CheckpointError(
            f"{where}: tensors do not match the metadata's architecture (missing {missing[:6]}, unexpected {extra[:6]})"
        )
    for name, shape in expected.items():
        t = tensors[name]
        if t.dtype != np.float32:
            raise CheckpointError(f"{where}: tensor {name} must be float32, got {t.dtype}")
        if tuple(t.shape) != shape:
            raise CheckpointError(
                f"{where}: tensor {name} has shape {tuple(t.shape)}, metadata implies {shape} "
                f"(obs_dim={meta.obs_dim}, param_dim={meta.param_dim}, act_dim={meta.act_dim}, "
                f"hidden={list(meta.hidden)})"
            )
        if not np.isfinite(t).all():
            raise CheckpointError(f"{where}: tensor {name} holds non-finite values")


def save_policy(path: str | Path, meta: CheckpointMeta, tensors: Mapping[str, np.ndarray]) -> Path:
    """Validate, then write atomically (a reader never sees half a file). Returns the path.

    The actor only: train.* tensors go in the training-state file (save_member_files writes both)."""
    path = Path(path)
    tensors = {n: np.ascontiguousarray(t, dtype=np.float32) for n, t in tensors.items()}
    meta.check(str(path))
    if train := sorted(n for n in tensors if n.startswith(TRAINING_PREFIX)):
        raise CheckpointError(f"{path}: {train[:3]}...: training state goes in the training-state file, not here")
    _check_tensors(meta, tensors, str(path))
    meta_doc = meta.to_dict()
    header = {"format": FORMAT, "meta": meta_doc, "sha256": content_sha256(meta_doc, tensors)}
    data = st_save(tensors, metadata={METADATA_KEY: json.dumps(header, sort_keys=True, allow_nan=False)})
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, data)
    return path


def read_member_file(path: Path, what: str, limit: int, error: type[CheckpointError] = CheckpointError) -> bytes:
    """The bytes of a member file (``what``: "checkpoint", "member ONNX"), read once; ``error`` says why not."""
    where = str(path)
    try:
        info = path.stat()
        # A FIFO or device would block or never end; a huge file would be read whole. Stat first.
        if stat.S_ISDIR(info.st_mode):
            raise error(f"{where}: expected a {what} file, found a directory")
        if not stat.S_ISREG(info.st_mode):
            raise error(f"{where}: expected a regular {what} file, found a special file")
        if info.st_size > limit:
            raise error(f"{where}: {info.st_size} bytes is larger than any {what} (at most {limit})")
        data = path.read_bytes()
    except FileNotFoundError:
        raise error(f"{where}: {what} file does not exist") from None
    except OSError as exc:
        raise error(f"{where}: cannot read {what} ({exc.strerror})") from None
    if not data:
        raise error(f"{where}: {what} file is empty")
    return data


def read_checkpoint(
    path: str | Path,
    *,
    family: str | None = None,
    obs_dim: int | None = None,
    act_dim: int | None = None,
    param_dim: int | None = None,
) -> tuple[CheckpointMeta, dict[str, np.ndarray], str]:
    """Parse and fully validate a checkpoint: (meta, tensors, sha256 of the file)."""
    path = Path(path)
    where = str(path)
    data = read_member_file(path, "checkpoint", MAX_CHECKPOINT_BYTES)
    metadata = _header_metadata(data, where, METADATA_KEY, "pacman policy checkpoint")
    if isinstance(metadata, dict) and metadata.get("format") == OLD_FORMAT:
        raise CheckpointError(
            f"{where}: format {OLD_FORMAT!r} is no longer loaded: its hash covered the tensors "
            f"but not the metadata (normalisation statistics, action bounds), so damage there "
            f"went unnoticed; re-save the member with save_policy ({FORMAT!r}) or retrain it"
        )
    if not isinstance(metadata, dict) or metadata.get("format") != FORMAT:
        raise CheckpointError(f"{where}: not a pacman policy checkpoint ('format' must be {FORMAT!r})")
    if not isinstance(metadata.get("sha256"), str):
        raise CheckpointError(f"{where}: header metadata must hold a 'sha256' string")
    # Every meta field is validated first, which also makes the parsed dict canonical JSON (no NaN).
    meta = CheckpointMeta.from_dict(metadata.get("meta"), where)
    try:
        tensors = st_load(data)
    except Exception as exc:  # safetensors raises its own error type (and others on odd input)
        raise CheckpointError(f"{where}: corrupt or truncated tensor data ({exc})") from None
    computed = content_sha256(metadata["meta"], tensors)
    if computed != metadata["sha256"]:
        raise CheckpointError(
            f"{where}: corrupt: the metadata or tensors do not match the stored sha256 (stored "
            f"{metadata['sha256']}, computed {computed})"
        )
    _check_tensors(meta, tensors, where)
    for name, want in (("family", family), ("obs_dim", obs_dim), ("act_dim", act_dim), ("param_dim", param_dim)):
        if want is not None and getattr(meta, name) != want:
            raise CheckpointError(f"{where}: {name} is {getattr(meta, name)!r}, expected {want!r}")
    return meta, tensors, sha256_bytes(data)


def _header_metadata(data: bytes, where: str, key: str, what: str) -> object:
    """The JSON object under ``key`` in a safetensors file's header metadata (CheckpointError naming ``what``)."""
    if len(data) < 8:
        raise CheckpointError(
            f"{where}: truncated ({len(data)} bytes; a safetensors file starts with an 8-byte header size)"
        )
    n = int.from_bytes(data[:8], "little")
    if n > MAX_HEADER_BYTES:
        raise CheckpointError(f"{where}: not a safetensors file (header size {n} is implausible)")
    if 8 + n > len(data):
        raise CheckpointError(f"{where}: truncated (header claims {n} bytes, file has {len(data) - 8} after the size)")
    try:
        header = json.loads(data[8 : 8 + n].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise CheckpointError(f"{where}: not a safetensors file (header is not JSON)") from None
    st_meta = header.get("__metadata__") if isinstance(header, dict) else None
    if not isinstance(st_meta, dict) or key not in st_meta:
        raise CheckpointError(f"{where}: not a {what} (no {key!r} in the header metadata)")
    try:
        return json.loads(st_meta[key])
    except (json.JSONDecodeError, TypeError):
        raise CheckpointError(f"{where}: header metadata {key!r} is not valid JSON") from None


def split_training(tensors: Mapping[str, np.ndarray]) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(actor tensors, train.* tensors) of one member's tensors."""
    train = {n: t for n, t in tensors.items() if n.startswith(TRAINING_PREFIX)}
    return {n: t for n, t in tensors.items() if n not in train}, train


def save_member_files(path: str | Path, meta: CheckpointMeta, tensors: Mapping[str, np.ndarray]) -> Path:
    """The member file (actor and normaliser) at ``path`` and, when ``tensors`` hold train.* ones, the
    training-state file beside it, bound to the member file by its sha256. Returns the member file's path.

    The member is written first: a process killed in between leaves a training state bound to the old member,
    which read_training_tensors refuses rather than pairs with the wrong actor."""
    actor, train = split_training(tensors)
    path = save_policy(path, meta, actor)
    state = training_state_path(path)
    if not train:
        state.unlink(missing_ok=True)  # an older state would describe other weights
        return path
    train = {n: np.ascontiguousarray(t, dtype=np.float32) for n, t in train.items()}
    _check_training(meta, train, str(state))
    binding = {"member_sha256": sha256_bytes(path.read_bytes())}
    header = {"format": TRAINING_FORMAT, **binding, "sha256": content_sha256(binding, train)}
    atomic_write(state, st_save(train, metadata={TRAINING_KEY: json.dumps(header, sort_keys=True)}))
    return path


def read_training_tensors(
    path: str | Path,
    *,
    family: str | None = None,
    obs_dim: int | None = None,
    act_dim: int | None = None,
    param_dim: int | None = None,
) -> tuple[CheckpointMeta, dict[str, np.ndarray], str]:
    """read_checkpoint, plus the member's training state where it has one: from the training-state file beside
    it, or from the member file itself when it predates the split. Only training and fine-tuning call this."""
    meta, tensors, sha = read_checkpoint(path, family=family, obs_dim=obs_dim, act_dim=act_dim, param_dim=param_dim)
    state = training_state_path(Path(path))
    if split_training(tensors)[1] or not state.exists():
        return meta, tensors, sha
    where = str(state)
    data = read_member_file(state, "training state", MAX_CHECKPOINT_BYTES)
    header = _header_metadata(data, where, TRAINING_KEY, "pacman training-state file")
    if not isinstance(header, dict) or header.get("format") != TRAINING_FORMAT:
        raise CheckpointError(f"{where}: not a pacman training-state file ('format' must be {TRAINING_FORMAT!r})")
    if set(header) != {"format", "member_sha256", "sha256"} or not all(isinstance(v, str) for v in header.values()):
        raise CheckpointError(f"{where}: header must hold exactly the strings 'format', 'member_sha256', 'sha256'")
    if header["member_sha256"] != sha:
        raise CheckpointError(
            f"{where}: belongs to another version of {path} (member sha256 {header['member_sha256']}, the file has "
            f"{sha}): the two were not written together; retrain, or delete it to fine-tune with fresh critics"
        )
    try:
        train = st_load(data)
    except Exception as exc:  # safetensors raises its own error type (and others on odd input)
        raise CheckpointError(f"{where}: corrupt or truncated tensor data ({exc})") from None
    computed = content_sha256({"member_sha256": header["member_sha256"]}, train)
    if computed != header["sha256"]:
        raise CheckpointError(f"{where}: corrupt: the tensors do not match the stored sha256 (computed {computed})")
    _check_training(meta, train, where)
    return meta, tensors | train, sha


def _check_training(meta: CheckpointMeta, train: Mapping[str, np.ndarray], where: str) -> None:
    """A training state's tensors are exactly the train.* ones of ``meta``'s architecture."""
    _check_shapes(meta, training_shapes(meta, critic_layer_norm(train)), train, where)
