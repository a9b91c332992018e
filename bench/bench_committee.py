"""Benchmark of committee construction: GIA at scale in 1-D and 2-D, gradient coverage in 3072-d.

Each instance is timed for the method under test and for the KMeans++ baseline in the same run
(the machine is shared, so only same-run ratios mean anything), and their coverages are printed
side by side.

    .venv/bin/python bench/bench_committee.py            # all instances
    .venv/bin/python bench/bench_committee.py --repeats 3 --only gia_2d
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pacman_ros.committee import build_cover
from pacman_ros.committee.cover import Cover
from pacman_ros.committee.gea import gea_cover
from pacman_ros.committee.gia import gia_cover

EMBEDDINGS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "metaworld_mt50_phi3_embeddings.npz"


@dataclass
class Instance:
    """One benchmark instance: tasks, committee size, radius, and the methods to compare with KMeans++."""

    name: str
    make: Callable[[], np.ndarray]  # builds the (n, d) task parameters
    k: int
    epsilon: float
    methods: tuple[str, ...]


def _phi3_train() -> np.ndarray:
    with np.load(EMBEDDINGS, allow_pickle=False) as npz:
        return npz["embeddings"][npz["split"] == "train"].astype(np.float64)


# "-greedy" variants are the plain greedy without the local search, i.e. the (1 - 1/e) algorithm alone.
VARIANTS: dict[str, Callable[[np.ndarray, int, float], Cover]] = {
    "gia-greedy": lambda p, k, e: gia_cover(p, k, e, refine=False),
    "gea-greedy": lambda p, k, e: gea_cover(p, k, e, refine=False),
}

INSTANCES = [
    Instance("gia_1d", lambda: np.random.default_rng(0).uniform(0.0, 3.0, (10_000, 1)), 5, 0.25, ("gia", "gia-greedy")),
    Instance("gia_2d", lambda: np.random.default_rng(0).uniform(0.0, 1.0, (2_000, 2)), 8, 0.1,
             ("gia", "gia-greedy", "gea", "gea-greedy")),  # fmt: skip
    Instance("gradient_3072d", _phi3_train, 3, 0.8, ("gradient", "gea")),
]


def run_method(method: str, params: np.ndarray, k: int, epsilon: float) -> Cover:
    """A build_cover method, or one of the greedy-only variants."""
    return VARIANTS[method](params, k, epsilon) if method in VARIANTS else build_cover(params, k, epsilon, method)


def timed(fn: Callable[[], Cover], repeats: int) -> tuple[Cover, float]:
    """The result and the median wall time of ``repeats`` calls."""
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    assert result is not None
    return result, statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=1, help="timed calls per method; the median is shown (default 1)")
    parser.add_argument("--only", choices=[i.name for i in INSTANCES], action="append", help="run only these instances")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")
    print(f"{'instance':<15} {'n x d':>11} {'K':>2} {'eps':>5}  {'method':<10} {'coverage':>8} {'seconds':>8}  "
          f"{'kmeans cov':>10} {'kmeans s':>8}  {'cov ratio':>9} {'time ratio':>10}")  # fmt: skip
    for inst in INSTANCES:
        if args.only and inst.name not in args.only:
            continue
        params = inst.make()
        baseline, base_s = timed(lambda: build_cover(params, inst.k, inst.epsilon, "kmeans"), args.repeats)
        for method in inst.methods:
            cover, secs = timed(lambda: run_method(method, params, inst.k, inst.epsilon), args.repeats)
            shape = f"{params.shape[0]}x{params.shape[1]}"
            ratio = cover.coverage / baseline.coverage if baseline.coverage else float("inf")
            print(f"{inst.name:<15} {shape:>11} {inst.k:>2} {inst.epsilon:>5g}  {method:<10} {cover.coverage:>8.3f} "
                  f"{secs:>8.2f}  {baseline.coverage:>10.3f} {base_s:>8.2f}  {ratio:>9.2f} {secs / base_s:>10.1f}")  # fmt: skip
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
