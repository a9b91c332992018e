"""Bad member checkpoints through load_policy: each is refused with a reason, nothing in it ever runs,
and a member already loaded keeps acting exactly as before.

Damage is generated (cut points, bit flips, random bytes) or crafted (valid safetensors that lie,
pickles whose unpickling would create a marker directory). Decision recorded here and in
docs/reliability.md: NaN or inf weights are refused at load, because a member that can only emit NaN
actions would end every episode as a fault, while the refusal keeps the old member acting.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import pickle
import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from safetensors.numpy import load as st_load
from safetensors.numpy import save as st_save

from pacman_ros.policy.checkpoint import METADATA_KEY, CheckpointError, content_sha256
from pacman_ros.policy.inference import Policy, load_policy
from pacman_ros.rl.ensemble_checkpoint import init_policy_checkpoint
from pacman_ros.sim.env import make_env

RELIABLE = settings.get_profile("reliability")
FAMILY, OBS, ACT, PAR = "halfcheetah_vel", 17, 6, 1
EXPECT = dict(family=FAMILY, obs_dim=OBS, act_dim=ACT, param_dim=PAR)  # what a halfcheetah policy node passes


# -- helpers -----------------------------------------------------------------------------------------
@pytest.fixture()
def good(tmp_path: Path) -> Path:
    return init_policy_checkpoint(
        tmp_path / "good.safetensors", family=FAMILY, obs_dim=OBS, act_dim=ACT, param_dim=PAR, seed=1, hidden=(16, 16)
    )


def header_size(data: bytes) -> int:
    return int.from_bytes(data[:8], "little")


def parts(data: bytes) -> tuple[dict, dict[str, np.ndarray]]:
    """(the pacman metadata JSON, the tensors) of a valid checkpoint, read without our loader."""
    header = json.loads(data[8 : 8 + header_size(data)])
    return json.loads(header["__metadata__"][METADATA_KEY]), dict(st_load(data))


def rebuild(meta_doc: dict, tensors: dict[str, np.ndarray]) -> bytes:
    """A well-formed safetensors file with exactly this metadata and these tensors (nothing recomputed)."""
    return st_save(tensors, metadata={METADATA_KEY: json.dumps(meta_doc)})


def rehashed(doc: dict, tensors: dict[str, np.ndarray]) -> dict:
    """``doc`` with the sha256 the loader computes for its meta and these tensors: a lie that hashes correctly."""
    return {**doc, "sha256": content_sha256(doc["meta"], tensors)}


def refused(path: Path, *words: str, **expect: object) -> CheckpointError:
    """load_policy refuses the file, the reason names it and contains ``words``."""
    with pytest.raises(CheckpointError) as caught:
        load_policy(path, **expect)  # type: ignore[arg-type]
    message = str(caught.value)
    assert str(path) in message, message
    for word in words:
        assert word in message, f"{word!r} not in: {message}"
    return caught.value


def sample_actions(policy: Policy) -> np.ndarray:
    rng = np.random.default_rng(5)
    return policy.act(rng.normal(size=(8, policy.meta.obs_dim)), rng.uniform(0, 3, size=(8, policy.meta.param_dim)))


# -- missing, empty, truncated, random ---------------------------------------------------------------
def test_missing_a_directory_and_empty_are_refused(tmp_path: Path) -> None:
    refused(tmp_path / "nothing.safetensors", "does not exist")
    refused(tmp_path, "directory")
    (tmp_path / "empty.safetensors").write_bytes(b"")
    refused(tmp_path / "empty.safetensors", "empty")


def test_every_truncation_is_refused(good: Path, tmp_path: Path) -> None:
    data = good.read_bytes()
    end = 8 + header_size(data)
    fixed = [1, 7, 8, 9, end // 2, end - 1, end, end + 1, (end + len(data)) // 2, len(data) - 4, len(data) - 1]
    cut_file = tmp_path / "cut.safetensors"
    for cut in fixed:
        cut_file.write_bytes(data[:cut])
        refused(cut_file)

    @RELIABLE
    @given(cut=st.integers(0, len(data) - 1))
    def check(cut: int) -> None:
        cut_file.write_bytes(data[:cut])
        refused(cut_file)

    check()


def test_random_bytes_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "noise.safetensors"

    @RELIABLE
    @given(noise=st.binary(min_size=1, max_size=4096), plausible=st.booleans())
    def check(noise: bytes, plausible: bool) -> None:
        # half the time, a header size that fits the file, so parsing gets past the first check
        prefix = (len(noise) // 2).to_bytes(8, "little") if plausible else b""
        path.write_bytes(prefix + noise)
        refused(path)

    check()


def test_flipped_bits_in_the_size_or_the_tensors_are_refused(good: Path, tmp_path: Path) -> None:
    data = good.read_bytes()
    tensors_start = 8 + header_size(data)
    path = tmp_path / "flipped.safetensors"

    @RELIABLE
    @given(position=st.integers(0, 7) | st.integers(tensors_start, len(data) - 1), bit=st.integers(0, 7))
    def check(position: int, bit: int) -> None:
        damaged = bytearray(data)
        damaged[position] ^= 1 << bit
        path.write_bytes(bytes(damaged))
        refused(path)

    check()


def test_a_flipped_digit_in_the_metadata_is_refused(good: Path, tmp_path: Path) -> None:
    """'action_high': [1.0] -> [9.0] still parses and would give actions up to 9: the sha256 covers the meta."""
    data = good.read_bytes()
    spot = data.index(b'action_high\\": [1.0') + len(b'action_high\\": [')
    damaged = data[:spot] + b"9" + data[spot + 1 :]
    path = tmp_path / "flipped-meta.safetensors"
    path.write_bytes(damaged)
    refused(path, "corrupt", "metadata or tensors", "sha256")


def test_flipped_bits_in_the_header_are_refused_or_change_nothing(good: Path, tmp_path: Path) -> None:
    """Anywhere in the JSON header. A flip may keep the meaning (an exponent's 'e' -> 'E'); then nothing differs."""
    data = good.read_bytes()
    reference = load_policy(good)
    path = tmp_path / "flipped-header.safetensors"

    @RELIABLE
    @given(position=st.integers(8, 8 + header_size(data) - 1), bit=st.integers(0, 7))
    def check(position: int, bit: int) -> None:
        damaged = bytearray(data)
        damaged[position] ^= 1 << bit
        path.write_bytes(bytes(damaged))
        try:
            policy = load_policy(path)
        except CheckpointError as exc:
            assert str(path) in str(exc)
            return
        assert policy.meta == reference.meta, f"byte {position} bit {bit}: loaded with other metadata"
        np.testing.assert_array_equal(sample_actions(policy), sample_actions(reference))

    check()


# -- valid safetensors that are the wrong thing or lie -----------------------------------------------
@pytest.fixture(scope="module")
def real_dims() -> dict[str, tuple[int, int, int]]:
    """(obs_dim, act_dim, param_dim) of every simulated family, as its env reports them."""
    dims = {}
    for name in ("halfcheetah_vel", "humanoid_dir", "metaworld_mt50"):
        env = make_env(name)
        dims[name] = (env.observation_space.shape[0], env.action_space.shape[0], env.family.param_dim)
        env.close()
    return dims


@pytest.mark.parametrize(
    "written, expected",
    [
        (w, e)
        for w in ("halfcheetah_vel", "humanoid_dir", "metaworld_mt50")
        for e in ("halfcheetah_vel", "humanoid_dir", "metaworld_mt50")
        if w != e
    ],
)
def test_a_member_of_another_family_is_refused(written: str, expected: str, real_dims: dict, tmp_path: Path) -> None:
    obs, act, par = real_dims[written]
    path = init_policy_checkpoint(
        tmp_path / "other.safetensors", family=written, obs_dim=obs, act_dim=act, param_dim=par, hidden=(8,)
    )
    e_obs, e_act, e_par = real_dims[expected]
    refused(path, "expected", family=expected, obs_dim=e_obs, act_dim=e_act, param_dim=e_par)
    # a file that claims the right family but has another family's dimensions is refused on them
    lying = init_policy_checkpoint(
        tmp_path / "lying.safetensors", family=expected, obs_dim=obs, act_dim=act, param_dim=par, hidden=(8,)
    )
    refused(lying, "expected", family=expected, obs_dim=e_obs, act_dim=e_act, param_dim=e_par)


def _set(key: str, value: object) -> Callable[[dict], None]:
    def change(meta: dict) -> None:
        meta[key] = value

    return change


def _resize(dim_key: str, n: int, *vector_keys: str) -> Callable[[dict], None]:
    """A dimension that disagrees with the tensors, with its own vectors made consistent to get past them."""

    def change(meta: dict) -> None:
        meta[dim_key] = n
        for key in vector_keys:
            meta[key] = [meta[key][0]] * n

    return change


# name -> (change to the "meta" object, words the refusal must contain)
LYING_META: dict[str, tuple[Callable[[dict], None], tuple[str, ...]]] = {
    "obs_dim bigger": (_resize("obs_dim", OBS + 1, "obs_mean", "obs_std"), ("metadata implies",)),
    "act_dim bigger": (_resize("act_dim", ACT + 2, "action_low", "action_high"), ("metadata implies",)),
    "param_dim zero": (_resize("param_dim", 0, "param_mean", "param_std"), ("metadata implies",)),
    "hidden wider": (_set("hidden", [16, 32]), ("metadata implies",)),
    "hidden deeper": (_set("hidden", [16, 16, 16]), ("architecture",)),
    "activation": (_set("activation", "tanh"), ("activation",)),
    "family empty": (_set("family", ""), ("family",)),
    "steps negative": (_set("steps", -1), ("steps",)),
    "obs_dim a string": (_set("obs_dim", "17"), ("obs_dim",)),
    "obs_std zero": (_set("obs_std", [0.0] * OBS), ("std",)),
    "obs_mean NaN": (_set("obs_mean", [math.nan] * OBS), ("obs_mean",)),
    "action bounds inverted": (_set("action_low", [1.0] * ACT), ("action_low",)),
    "action bound inf": (_set("action_high", [math.inf] * ACT), ("action_high",)),
    "obs_mean too short": (_set("obs_mean", [0.0] * (OBS - 1)), ("obs_mean",)),
    "unknown field": (_set("code", "__import__('os')"), ("unexpected",)),
}


@pytest.mark.parametrize("case", sorted(LYING_META))
def test_metadata_that_lies_about_the_tensors_is_refused(case: str, good: Path, tmp_path: Path) -> None:
    change, words = LYING_META[case]
    doc, tensors = parts(good.read_bytes())
    change(doc["meta"])
    try:
        doc = rehashed(doc, tensors)
    except ValueError:  # NaN or inf has no canonical JSON, so no sha256 can match: the field must be named anyway
        pass
    path = tmp_path / "lying.safetensors"
    path.write_bytes(rebuild(doc, tensors))
    refused(path, *words)


def test_a_false_or_missing_hash_and_a_foreign_format_are_refused(good: Path, tmp_path: Path) -> None:
    doc, tensors = parts(good.read_bytes())
    path = tmp_path / "lying.safetensors"
    path.write_bytes(rebuild({**doc, "sha256": "0" * 64}, tensors))
    refused(path, "corrupt", f"stored {'0' * 64}, computed {content_sha256(doc['meta'], tensors)}")
    path.write_bytes(rebuild({k: v for k, v in doc.items() if k != "sha256"}, tensors))
    refused(path, "'sha256' string")
    path.write_bytes(rebuild({**doc, "format": "pacman-policy/0"}, tensors))
    refused(path, "format")
    path.write_bytes(st_save(tensors))  # the right tensors, no metadata at all
    refused(path, "not a pacman policy checkpoint")
    path.write_bytes(st_save(tensors, metadata={METADATA_KEY: "{not json"}))
    refused(path, "not valid JSON")


def test_a_format_1_checkpoint_is_refused_saying_why(good: Path, tmp_path: Path) -> None:
    """A faithful pacman-policy/1 file (its hash covered the tensors only) is refused, not loaded unchecked."""
    doc, tensors = parts(good.read_bytes())
    tensors_only = hashlib.sha256()
    for name in sorted(tensors):  # what the format-1 writer stored as weights_sha256
        tensors_only.update(f"{name}:{tensors[name].dtype.str}:{tensors[name].shape};".encode())
        tensors_only.update(tensors[name].tobytes())
    old = {"format": "pacman-policy/1", "meta": doc["meta"], "weights_sha256": tensors_only.hexdigest()}
    path = tmp_path / "member_0.safetensors"
    path.write_bytes(st_save(tensors, metadata={METADATA_KEY: json.dumps(old, sort_keys=True)}))
    refused(path, "'pacman-policy/1' is no longer loaded", "not the metadata", "re-save", "retrain")


def _with_tensor(name: str, make: Callable[[np.ndarray], np.ndarray | None]) -> Callable[[dict], dict]:
    def change(tensors: dict) -> dict:
        out = dict(tensors)
        new = make(out[name])
        if new is None:
            del out[name]
        else:
            out[name] = new
        return out

    return change


def _poison(value: float) -> Callable[[np.ndarray], np.ndarray]:
    def make(t: np.ndarray) -> np.ndarray:
        out = t.copy()
        out.flat[3] = value
        return out

    return make


# name -> (change to the tensors, words); the stored sha256 is recomputed with the loader's own function,
# so that only this change is under test
BAD_TENSORS: dict[str, tuple[Callable[[dict], dict], tuple[str, ...]]] = {
    "wrong shape": (
        _with_tensor("actor.hidden.0.weight", lambda t: np.zeros((OBS + PAR, 17), np.float32)),
        ("has shape",),
    ),
    "transposed": (_with_tensor("actor.mean.weight", lambda t: np.ascontiguousarray(t.T)), ("has shape",)),
    "missing tensor": (_with_tensor("actor.log_std.bias", lambda t: None), ("missing",)),
    "float64": (_with_tensor("actor.mean.bias", lambda t: t.astype(np.float64)), ("float32",)),
    "NaN weight": (_with_tensor("actor.hidden.1.weight", _poison(math.nan)), ("non-finite",)),
    "inf weight": (_with_tensor("actor.mean.weight", _poison(math.inf)), ("non-finite",)),
    "extra tensor": (lambda t: {**t, "actor.backdoor.weight": np.ones((2, 2), np.float32)}, ("unexpected",)),
}


@pytest.mark.parametrize("case", sorted(BAD_TENSORS))
def test_valid_safetensors_with_the_wrong_tensors_are_refused(case: str, good: Path, tmp_path: Path) -> None:
    change, words = BAD_TENSORS[case]
    doc, tensors = parts(good.read_bytes())
    tensors = change(tensors)
    path = tmp_path / "bad-tensors.safetensors"
    path.write_bytes(rebuild(rehashed(doc, tensors), tensors))
    refused(path, *words)


# -- files that would run code -----------------------------------------------------------------------
def _pickles(armed: object) -> dict[str, bytes]:
    """Every way a weights file can carry a pickle of ``armed`` (a payload that creates a marker when unpickled)."""
    out = {
        f"pickle protocol {p}": pickle.dumps({"actor.mean.weight": armed}, protocol=p)
        for p in range(pickle.HIGHEST_PROTOCOL + 1)
    }
    for label, zipped in (("torch.save zip", True), ("torch.save legacy", False)):
        buf = io.BytesIO()
        torch.save({"actor.mean.weight": armed}, buf, _use_new_zipfile_serialization=zipped)
        out[label] = buf.getvalue()
    buf = io.BytesIO()
    np.save(buf, np.array([armed], dtype=object), allow_pickle=True)
    out["numpy object array"] = buf.getvalue()
    return out


def test_pickles_are_refused_and_never_run(marker: Path, payload: type, good: Path, tmp_path: Path) -> None:
    # the payloads are live: unpickling a copy of each (armed with another marker, from memory) runs it
    canary = tmp_path / "canary"
    for label, data in _pickles(payload(canary)).items():
        if label.startswith("torch"):
            torch.load(io.BytesIO(data), weights_only=False)
        elif label.startswith("numpy"):
            np.load(io.BytesIO(data), allow_pickle=True)
        else:
            pickle.loads(data)
        assert canary.is_dir(), f"the {label} payload did not run: the test would prove nothing"
        canary.rmdir()
    # load_policy refuses every one, alone or appended to a real checkpoint, under the usual name
    valid = good.read_bytes()
    doc, tensors = parts(valid)
    path = tmp_path / "member_0.safetensors"
    reference = sample_actions(load_policy(good))
    for label, data in _pickles(payload(marker)).items():
        for variant in (data, valid + data):
            path.write_bytes(variant)
            refused(path)
            assert not marker.exists(), f"{label}: the payload ran"
        # carried as an inert string in the header metadata, it is just text: the member loads, nothing runs
        path.write_bytes(rebuild({**doc, "note": data.decode("latin-1")}, tensors))
        np.testing.assert_array_equal(sample_actions(load_policy(path, **EXPECT)), reference)
        assert not marker.exists(), f"{label}: the payload ran"


# -- the member already loaded keeps acting ----------------------------------------------------------
def test_the_loaded_member_keeps_acting_while_bad_files_are_refused(good: Path, marker: Path, payload: type) -> None:
    """A Policy holds its weights: refusals, and even its own file being overwritten, change nothing."""
    policy = load_policy(good, **EXPECT)
    before = sample_actions(policy)
    data = good.read_bytes()
    doc, tensors = parts(data)
    noise = np.random.default_rng(0).bytes(len(data))
    bad_versions = [
        b"",
        data[:100],
        data[:-1],
        noise,
        rebuild({**doc, "sha256": "0" * 64}, tensors),
        *_pickles(payload(marker)).values(),
    ]
    for bad in bad_versions:
        good.write_bytes(bad)  # the very file the member was loaded from
        refused(good, **EXPECT)
        np.testing.assert_array_equal(sample_actions(policy), before)
    assert not marker.exists()


def test_a_fifo_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "member.safetensors"
    os.mkfifo(fifo)
    writer = os.open(fifo, os.O_RDWR | os.O_NONBLOCK)  # an open writer, never closed while the loader runs:
    answer: list[BaseException] = []  # a loader that reads the FIFO waits on it for ever

    def load() -> None:
        try:
            load_policy(fifo)
        except BaseException as err:
            answer.append(err)

    loader = threading.Thread(target=load, daemon=True)
    loader.start()
    loader.join(timeout=60)
    in_time = list(answer)  # what the loader answered while the writer was open
    os.close(writer)  # lets a blocked loader end
    loader.join(timeout=10)
    assert in_time, "the loader blocked on the FIFO for a minute"
    assert isinstance(in_time[0], CheckpointError) and "special file" in str(in_time[0]), in_time
