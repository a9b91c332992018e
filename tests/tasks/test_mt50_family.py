"""Meta-World MT50 families: the official split, the shipped text embeddings and the run-time embedder."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import pacman_ros
from pacman_ros.tasks.family import DescriptorError
from pacman_ros.tasks.metaworld_mt50 import (
    PHI3_PATH,
    MetaWorldMT50Phi3Family,
    default_phi3_path,
    load_descriptions,
    load_embeddings_npz,
)
from pacman_ros.tasks.registry import get_family

PHI3 = default_phi3_path()
# The file as converted from the official release; a changed value anywhere changes this.
PHI3_SHA256 = "9b4dd07c1091c06fef4ae364148739c67a4a757e8ed0259fefda7548d0c6e5f2"


def linf(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)))


def test_descriptions_cover_exactly_the_metaworld_v3_tasks() -> None:
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS

    assert sorted(load_descriptions()) == sorted(ALL_V3_ENVIRONMENTS)


def test_family_builds_from_the_cache_without_loading_the_model() -> None:
    code = textwrap.dedent(
        """
        import sys
        from pacman_ros.tasks.registry import get_family
        f = get_family("metaworld_mt50")
        f.resolve(task_id="reach-v3")
        f.resolve(description=f.get_task("reach-v3").description)  # a shipped description needs no model
        assert "sentence_transformers" not in sys.modules and "torch" not in sys.modules, sorted(sys.modules)
        print(f.param_dim, len(f.tasks("train")), len(f.tasks("test")))
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["384", "30", "20"]


def test_minilm_embeddings_put_the_drawer_tasks_closer_than_drawer_and_basketball() -> None:
    family = get_family("metaworld_mt50")
    opened, closed, ball = (family.get_task(n).params for n in ("drawer-open-v3", "drawer-close-v3", "basketball-v3"))
    assert linf(opened, closed) < linf(opened, ball)
    assert linf(opened, closed) < linf(closed, ball)
    assert np.allclose(np.linalg.norm(family.params_matrix("all"), axis=1), 1.0, atol=1e-5)


def test_the_package_ships_the_released_phi3_embeddings() -> None:
    assert PHI3 == PHI3_PATH and PHI3.is_relative_to(Path(pacman_ros.__file__).parent)  # no file beside the repo
    assert hashlib.sha256(PHI3.read_bytes()).hexdigest() == PHI3_SHA256
    assert (PHI3.parent / "README.md").read_text().count("CERL-WUSTL/PACMAN") == 1  # its provenance beside it


def test_split_is_the_official_one_and_phi3_vectors_are_the_released_ones() -> None:
    family = MetaWorldMT50Phi3Family(PHI3)
    with np.load(PHI3, allow_pickle=False) as data:
        official = dict(zip(data["names_v3"].tolist(), data["split"].tolist()))
        released = dict(zip(data["names_v3"].tolist(), data["embeddings"]))
    for split in ("train", "test"):
        assert {t.task_id for t in family.tasks(split)} == {n for n, s in official.items() if s == split}
        assert {t.task_id for t in get_family("metaworld_mt50").tasks(split)} == {
            t.task_id for t in family.tasks(split)
        }
    assert family.param_dim == 3072
    np.testing.assert_array_equal(family.get_task("hammer-v3").params, released["hammer-v3"].astype(np.float64))
    train = family.params_matrix("train")
    distances = np.max(np.abs(train[:, None] - train[None]), axis=2)[np.triu_indices(30, 1)]
    assert distances.min() == pytest.approx(0.32, abs=0.01) and distances.max() == pytest.approx(2.36, abs=0.01)
    assert linf(family.get_task("drawer-open-v3").params, family.get_task("drawer-close-v3").params) < linf(
        family.get_task("drawer-open-v3").params, family.get_task("basketball-v3").params
    )


def test_embeddings_file_path_can_be_chosen_and_is_validated(tmp_path) -> None:
    names = list(load_descriptions())
    good = tmp_path / "emb.npz"
    np.savez(good, embeddings=np.ones((50, 8), np.float32), names_v3=np.array(names))
    assert MetaWorldMT50Phi3Family(good).param_dim == 8
    bad = tmp_path / "short.npz"
    np.savez(bad, embeddings=np.ones((3, 8), np.float32), names_v3=np.array(names[:3]))
    with pytest.raises(DescriptorError, match="no embedding for 47"):
        load_embeddings_npz(bad, names)
    with pytest.raises(DescriptorError, match="not found"):
        MetaWorldMT50Phi3Family(tmp_path / "missing.npz")


def test_params_land_on_the_nearest_known_task() -> None:
    family = get_family("metaworld_mt50")
    hammer = family.get_task("hammer-v3")
    assert family.resolve(params=hammer.params.tolist()) is hammer
    moved = np.clip(hammer.params + 0.001, -1, 1)
    task = family.resolve(params=moved.tolist())
    assert task.task_id == "hammer-v3" and np.array_equal(task.params, moved)


# Runs in a fresh interpreter whose sockets cannot connect: the model must come from the wheel alone.
OFFLINE_SCRIPT = textwrap.dedent(
    """
    import json, socket, sys
    import numpy as np

    def refuse(*args, **kwargs):
        raise OSError("network access attempted")
    socket.socket.connect = refuse
    socket.create_connection = refuse

    from pacman_ros.tasks.embedding import default_embedder
    from pacman_ros.tasks.registry import get_family
    family = get_family("metaworld_mt50")
    tasks = family.tasks("all")
    fresh = default_embedder().embed([t.description for t in tasks]).astype(np.float64)
    cache_error = float(np.max(np.abs(fresh - family.params_matrix("all"))))
    new = family.resolve(description="slide the drawer shut")
    direct = default_embedder().embed(["slide the drawer shut"])[0]
    phi3 = None
    try:
        phi3 = get_family("metaworld_mt50_phi3").resolve(description="slide the drawer shut").task_id
    except Exception as exc:
        phi3 = type(exc).__name__
    print(json.dumps(dict(cache_error=cache_error, new_id=new.task_id, dim=int(new.params.size),
                          same=bool(np.allclose(new.params, direct, atol=1e-6)), phi3=phi3)))
    """
)


def test_text_embeddings_load_offline_and_embed_new_descriptions() -> None:
    env = dict(os.environ, HF_HUB_OFFLINE="1", TRANSFORMERS_OFFLINE="1")
    out = subprocess.run([sys.executable, "-c", OFFLINE_SCRIPT], capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 0, out.stderr[-3000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["cache_error"] < 1e-4  # the shipped cache is what the model computes from the descriptions
    assert result["dim"] == 384 and result["same"]
    assert result["new_id"] == "drawer-close-v3"
    assert result["phi3"] == "drawer-close-v3"
