"""Regenerate pacman_ros/tasks/data/metaworld_mt50_minilm.npz from the project's Meta-World task descriptions.

Run after editing pacman_ros/tasks/data/metaworld_descriptions.json (the family refuses a stale cache):
    .venv/bin/python tools/embed_mt50_descriptions.py
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from pacman_ros.tasks.embedding import MODEL_NAME, default_embedder, text_sha256
from pacman_ros.tasks.metaworld_mt50 import MINILM_CACHE_PATH, load_descriptions


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=MINILM_CACHE_PATH, help="where to write the .npz")
    args = parser.parse_args(argv)
    descriptions = load_descriptions()
    names = list(descriptions)
    start = time.perf_counter()
    print(f"embedding {len(names)} descriptions with {MODEL_NAME} (the model loads first) ...", file=sys.stderr)
    vectors = default_embedder().embed([descriptions[n] for n in names])
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(args.out.name + ".tmp.npz")
    np.savez_compressed(
        tmp,
        names=np.array(names),
        embeddings=vectors.astype(np.float32),
        description_sha256=np.array([text_sha256(descriptions[n]) for n in names]),
        model=np.array(MODEL_NAME),
    )
    tmp.replace(args.out)
    print(f"wrote {args.out} ({vectors.shape[0]} x {vectors.shape[1]} float32) in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
