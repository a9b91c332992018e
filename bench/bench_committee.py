"""Benchmark of committee construction, from 30 tasks up to 1,000,000, beside the KMeans++ baseline.

Every row runs in a fresh interpreter, so its peak resident memory (ru_maxrss) is its own; the
KMeans++ baseline (scikit-learn) runs the same way on the same instance. The machine is shared, so
repeat a row before trusting a small time difference.

    .venv/bin/python bench/bench_committee.py                 # every instance
    .venv/bin/python bench/bench_committee.py --only d2_100k --only d384_100k
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pacman_ros.committee import build_cover
from pacman_ros.committee.cover import Cover
from pacman_ros.committee.gea import gea_cover
from pacman_ros.committee.gia import gia_cover
from pacman_ros.committee.gradient import GradientConfig, gradient_cover
from pacman_ros.tasks.metaworld_mt50 import PHI3_PATH


@dataclass
class Instance:
    """One benchmark instance: tasks, committee size, radius, and the methods to compare with KMeans++."""

    name: str
    make: Callable[[], np.ndarray]  # builds the (n, d) task parameters
    k: int
    epsilon: float
    methods: tuple[str, ...]


def _phi3_train() -> np.ndarray:
    with np.load(PHI3_PATH, allow_pickle=False) as npz:
        return npz["embeddings"][npz["split"] == "train"].astype(np.float64)


def _uniform(n: int, d: int, high: float = 1.0) -> Callable[[], np.ndarray]:
    return lambda: np.random.default_rng(0).uniform(0.0, high, (n, d))


def _clusters(n: int, d: int) -> Callable[[], np.ndarray]:
    """Embedding-like tasks: 16 clusters of uneven sizes (Dirichlet) and widths (box noise of half-width 0.2 to 0.5)."""

    def make() -> np.ndarray:
        rng = np.random.default_rng(0)
        centres, sizes, widths = rng.normal(size=(16, d)), rng.dirichlet(np.ones(16)), rng.uniform(0.2, 0.5, 16)
        label = rng.choice(16, n, p=sizes)
        return centres[label] + rng.uniform(-1.0, 1.0, (n, d)) * widths[label, None]

    return make


# "-greedy" variants are the plain greedy without the local search or the recentre polish, i.e. the (1 - 1/e)
# algorithm alone; "gea-1024" samples 1,024 candidates (the default takes 2,048 once all n do not fit the budget);
# "gradient-1200" stops the minibatch run after 1,200 steps (the default allows 10,000); "-plain": no recentre.
VARIANTS: dict[str, Callable[[np.ndarray, int, float], Cover]] = {
    "gia-greedy": lambda p, k, e: gia_cover(p, k, e, refine=False),
    "gea-greedy": lambda p, k, e: gea_cover(p, k, e, refine=False, recentre=False),
    "gea-1024": lambda p, k, e: gea_cover(p, k, e, candidates=1024),
    "gea-1024-plain": lambda p, k, e: gea_cover(p, k, e, candidates=1024, recentre=False),
    "gradient-1200": lambda p, k, e: gradient_cover(p, k, e, config=GradientConfig(max_iters=1200, eval_every=200)),
    "gradient-1200-plain": lambda p, k, e: gradient_cover(
        p, k, e, config=GradientConfig(max_iters=1200, eval_every=200, recentre=False)
    ),
}

INSTANCES = [
    Instance("gia_1d", _uniform(10_000, 1, 3.0), 5, 0.25, ("gia", "gia-greedy")),
    Instance("gia_2d", _uniform(2_000, 2), 8, 0.1, ("gia", "gia-greedy", "gea", "gea-greedy")),
    Instance("gradient_3072d", _phi3_train, 3, 0.8, ("gradient", "gea")),
    Instance("d1_100k", _uniform(100_000, 1, 3.0), 8, 0.1, ("gia", "gea")),
    Instance("d2_100k", _uniform(100_000, 2), 8, 0.05, ("gia", "gea")),
    Instance(
        "d384_100k",
        _clusters(100_000, 384),
        8,
        0.6,
        ("gea-1024", "gea-1024-plain", "gradient-1200", "gradient-1200-plain"),
    ),
    # Issue 42's instance: every method at its defaults, each under 60 s and 4 GiB on 2 cores at the same coverage.
    Instance("d384_100k_eps025", _clusters(100_000, 384), 8, 0.25, ("gia", "gea", "gradient")),
    Instance("d2_1m", _uniform(1_000_000, 2), 8, 0.05, ("gea-1024",)),
]


def run_method(method: str, params: np.ndarray, k: int, epsilon: float) -> Cover:
    """A build_cover method, or one of the variants."""
    return VARIANTS[method](params, k, epsilon) if method in VARIANTS else build_cover(params, k, epsilon, method)


def one(instance: str, method: str) -> dict:
    """Run one method on one instance in this process: seconds, peak RSS (MiB), coverage or the refusal."""
    import torch

    torch.set_num_threads(1)
    inst = next(i for i in INSTANCES if i.name == instance)
    params = inst.make()
    start = time.perf_counter()
    try:
        coverage: float | str = run_method(method, params, inst.k, inst.epsilon).coverage
    except ValueError as err:  # a budget refusal, or GIA's of too many candidates: what to use instead
        coverage = f"refused: {err}"
    return {
        "seconds": time.perf_counter() - start,
        "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "coverage": coverage,
        "n": params.shape[0],
        "d": params.shape[1],
    }


def child(instance: str, method: str) -> dict:
    """``one`` in a fresh interpreter, so that the peak memory is this row's alone."""
    out = subprocess.run(
        [sys.executable, __file__, "--one", instance, method], capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", choices=[i.name for i in INSTANCES], action="append", help="run only these instances")
    parser.add_argument("--one", nargs=2, metavar=("INSTANCE", "METHOD"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(one(*args.one)))
        return 0
    print(
        f"{'instance':<15} {'n x d':>11} {'K':>2} {'eps':>5}  {'method':<19} {'coverage':>8} {'seconds':>8} "
        f"{'peak MiB':>8}  {'kmeans cov':>10} {'kmeans s':>8} {'kmeans MiB':>10}"
    )
    for inst in INSTANCES:
        if args.only and inst.name not in args.only:
            continue
        base = child(inst.name, "kmeans")
        for method in inst.methods:
            row = child(inst.name, method)
            cov = f"{row['coverage']:>8.3f}" if isinstance(row["coverage"], float) else f"{'refused':>8}"
            print(
                f"{inst.name:<15} {row['n']}x{row['d']:<5} {inst.k:>2} {inst.epsilon:>5g}  {method:<19} {cov} "
                f"{row['seconds']:>8.2f} {row['peak_mib']:>8.0f}  {base['coverage']:>10.3f} {base['seconds']:>8.2f} "
                f"{base['peak_mib']:>10.0f}"
            )
            if not isinstance(row["coverage"], float):
                print(f"    {row['coverage']}")
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
