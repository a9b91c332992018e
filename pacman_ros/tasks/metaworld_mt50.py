"""Meta-World MT50: the 50 v3 manipulation tasks, parameterised by embeddings of a description of each task.

Two parameter spaces, two registry names, so that a committee or a checkpoint always says which one it uses:

- ``metaworld_mt50``: all-MiniLM-L6-v2 embeddings (384-d) of the project's own descriptions
  (``data/metaworld_descriptions.json``). They are cached in ``data/metaworld_mt50_minilm.npz`` (written by
  ``tools/embed_mt50_descriptions.py``), so building the family never loads the model; the model loads
  only when a new description must be embedded.
- ``metaworld_mt50_phi3``: the official PACMAN Phi-3 embeddings (3072-d), shipped as
  ``data/metaworld_mt50_phi3_embeddings.npz`` (provenance in ``data/README.md``), to reproduce the paper's
  clusters. No Phi-3 model ships, so new text cannot be embedded into this space: a new
  description is matched (with MiniLM) to its nearest known task, whose Phi-3 vector it then gets.

Split: the official one, 30 training and 20 test tasks; the test tasks are the first 20 names in
alphabetical order. A descriptor always lands on a known task id, because the simulator can only run the
50 real environments: the nearest task under L-inf for a parameter vector, the most similar one (cosine,
the model's own metric) for a new text.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path

import numpy as np

from pacman_ros.tasks.embedding import EMBEDDING_DIM, MODEL_NAME, default_embedder, text_sha256
from pacman_ros.tasks.family import DescriptorError, Task, TaskFamily, quoted

DATA_DIR = Path(__file__).resolve().parent / "data"
DESCRIPTIONS_PATH = DATA_DIR / "metaworld_descriptions.json"
MINILM_CACHE_PATH = DATA_DIR / "metaworld_mt50_minilm.npz"
PHI3_ENV_VAR = "PACMAN_MT50_EMBEDDINGS"
PHI3_PATH = DATA_DIR / "metaworld_mt50_phi3_embeddings.npz"
N_TEST = 20  # the official split: the first 20 task names in alphabetical order are the test tasks
MAX_EPISODE_STEPS = 500  # Meta-World's max_path_length


@lru_cache(maxsize=1)
def load_descriptions() -> dict[str, str]:
    """The project's description of each of the 50 tasks, keyed by Meta-World v3 name, in name order."""
    with open(DESCRIPTIONS_PATH, encoding="utf-8") as f:
        raw = json.load(f)
    if len(raw) != 50 or not all(isinstance(v, str) and v.strip() for v in raw.values()):
        raise RuntimeError(f"{DESCRIPTIONS_PATH}: expected 50 non-empty descriptions, got {len(raw)}")
    return {name: raw[name] for name in sorted(raw)}


def official_split(names: Sequence[str]) -> dict[str, str]:
    """name -> "train" / "test" under the official split."""
    test = set(sorted(names)[:N_TEST])
    return {name: ("test" if name in test else "train") for name in names}


def default_phi3_path() -> Path:
    """Where the official embeddings are read from: $PACMAN_MT50_EMBEDDINGS, else the copy in the package."""
    return Path(os.environ[PHI3_ENV_VAR]) if os.environ.get(PHI3_ENV_VAR) else PHI3_PATH


def load_embeddings_npz(path: str | Path, expected_names: Sequence[str]) -> dict[str, np.ndarray]:
    """name -> embedding from an .npz with "embeddings" (50, d) and "names_v3" (or "names") (50,); no pickle."""
    path = Path(path)
    if not path.is_file():
        raise DescriptorError(
            f"embeddings file {path} not found: expected an .npz with 'embeddings' and 'names_v3' "
            f"(the package ships the official one as {PHI3_PATH}; unset ${PHI3_ENV_VAR} to use it)"
        )
    with np.load(path, allow_pickle=False) as data:
        name_key = "names_v3" if "names_v3" in data.files else "names"
        if "embeddings" not in data.files or name_key not in data.files:
            raise DescriptorError(f"{path}: expected keys 'embeddings' and 'names_v3'; found {sorted(data.files)}")
        embeddings = np.asarray(data["embeddings"], dtype=np.float64)
        names = [str(n) for n in data[name_key]]
    if embeddings.ndim != 2 or embeddings.shape[0] != len(names) or not np.all(np.isfinite(embeddings)):
        raise DescriptorError(f"{path}: expected finite embeddings of shape ({len(names)}, d); got {embeddings.shape}")
    missing = sorted(set(expected_names) - set(names))
    if missing:
        raise DescriptorError(f"{path}: no embedding for {len(missing)} task(s), e.g. {missing[:3]}")
    return {name: embeddings[i] for i, name in enumerate(names)}


def load_minilm_cache(descriptions: dict[str, str]) -> dict[str, np.ndarray]:
    """The cached MiniLM embeddings, refused if they were computed from other descriptions or another model."""
    with np.load(MINILM_CACHE_PATH, allow_pickle=False) as data:
        names = [str(n) for n in data["names"]]
        hashes = [str(h) for h in data["description_sha256"]]
        model = str(data["model"])
        embeddings = np.asarray(data["embeddings"], dtype=np.float64)
    stale = [n for n, h in zip(names, hashes) if n not in descriptions or text_sha256(descriptions[n]) != h]
    if model != MODEL_NAME or stale or set(names) != set(descriptions) or embeddings.shape[1] != EMBEDDING_DIM:
        raise RuntimeError(
            f"{MINILM_CACHE_PATH} does not match {DESCRIPTIONS_PATH.name} (stale: {stale[:3]}); "
            "regenerate it with: python tools/embed_mt50_descriptions.py"
        )
    return {name: embeddings[i] for i, name in enumerate(names)}


class MetaWorldMT50Family(TaskFamily):
    """MT50 with MiniLM text embeddings: new descriptions embed into the same space at run time."""

    name = "metaworld_mt50"
    has_success = True
    max_episode_steps = MAX_EPISODE_STEPS
    obs_dim = 39  # Meta-World v3, goal visible (as in its MT benchmarks)
    control_period_s = 0.0125  # Meta-World v3: timestep 0.0025 x frame_skip 5
    action_dim = 4
    env_class = "pacman_ros.sim.metaworld_mt50:MetaWorldMT50Env"

    def __init__(self) -> None:
        descriptions = load_descriptions()
        self._init_tasks(descriptions, load_minilm_cache(descriptions))
        # Unit-length embeddings: every coordinate lies in [-1, 1].
        self.param_low, self.param_high = -1.0, 1.0

    def _init_tasks(self, descriptions: dict[str, str], vectors: dict[str, np.ndarray]) -> None:
        split = official_split(list(descriptions))
        self._by_id = {n: Task(n, vectors[n], descriptions[n]) for n in descriptions}
        self._train = [t for n, t in self._by_id.items() if split[n] == "train"]
        self._test = [t for n, t in self._by_id.items() if split[n] == "test"]
        self._ids = list(self._by_id)
        self._matrix = np.stack([self._by_id[n].params for n in self._ids])
        self.param_dim = self._matrix.shape[1]

    def get_task(self, task_id: str) -> Task:
        if task_id in self._by_id:
            return self._by_id[task_id]
        return super().get_task(task_id)

    def nearest_task(self, params: np.ndarray) -> tuple[Task, float]:
        """The known task closest to a parameter vector under L-inf (the project's default norm), and the distance."""
        distances = np.max(np.abs(self._matrix - np.asarray(params, dtype=np.float64)), axis=1)
        best = int(np.argmin(distances))
        return self._by_id[self._ids[best]], float(distances[best])

    def most_similar_task(self, embedding: np.ndarray) -> Task:
        """The known task whose text embedding has the highest cosine similarity: the metric MiniLM was trained
        for, and in 384 dimensions a far better judge of which task words mean than L-inf (which confuses
        "close the window" with window-open)."""
        unit = self._matrix / np.linalg.norm(self._matrix, axis=1, keepdims=True)
        return self._by_id[self._ids[int(np.argmax(unit @ np.asarray(embedding, dtype=np.float64)))]]

    def task_from_params(self, params: np.ndarray, description: str = "") -> Task:
        """The params as given, labelled with the nearest known task (the environment the simulator will run)."""
        nearest, _ = self.nearest_task(params)
        if np.array_equal(nearest.params, params):
            return nearest
        return Task(nearest.task_id, params, description or nearest.description)

    def _known_description(self, description: str) -> Task | None:
        wanted = " ".join(description.split()).lower()
        for task in self._by_id.values():
            if " ".join(task.description.split()).lower() == wanted:
                return task
        return None

    def task_from_description(self, description: str) -> Task:
        """A shipped description gives its task (no model needed); new text is embedded with MiniLM."""
        known = self._known_description(self.check_description(description))
        if known is not None:
            return known
        params = self.check_params(default_embedder().embed([description])[0].astype(np.float64))
        return Task(self.most_similar_task(params).task_id, params, description)

    def check_task(self, task: Task) -> Task:
        """Valid params and a known task id (the simulator runs only the 50 environments) that agrees with them:
        the params' most similar task (a new text's embedding) or their nearest one (a parameter vector)."""
        super().check_task(task)
        if task.task_id not in self._by_id:
            self.get_task(task.task_id)
        similar = self.most_similar_task(task.params).task_id
        nearest = self.nearest_task(task.params)[0].task_id
        if task.task_id not in (similar, nearest):
            raise DescriptorError(
                f"task id {quoted(task.task_id)} of {self.name!r} does not match its params: they are most "
                f"similar to {similar!r} (nearest under L-inf: {nearest!r}); expected an id and params that agree "
                "(as resolve() builds them)"
            )
        return task


class MetaWorldMT50Phi3Family(MetaWorldMT50Family):
    """MT50 with the official Phi-3 embeddings (3072-d), as released with the PACMAN code."""

    name = "metaworld_mt50_phi3"

    def __init__(self, path: str | Path | None = None) -> None:
        descriptions = load_descriptions()
        self.embeddings_path = Path(path) if path is not None else default_phi3_path()
        self._init_tasks(descriptions, load_embeddings_npz(self.embeddings_path, list(descriptions)))
        # No natural bounds in this space: refuse what lies far outside the released vectors (a wrong file or unit).
        bound = float(np.ceil(2.0 * np.abs(self._matrix).max()))
        self.param_low, self.param_high = -bound, bound

    def task_from_description(self, description: str) -> Task:
        """New text cannot be embedded with Phi-3 here: it goes to the nearest known task under MiniLM."""
        known = self._known_description(self.check_description(description))
        if known is not None:
            return known
        from pacman_ros.tasks.registry import get_family  # the registry imports this module lazily

        text_task = get_family("metaworld_mt50").task_from_description(description)
        nearest = self._by_id[text_task.task_id]
        return Task(nearest.task_id, nearest.params, description)
