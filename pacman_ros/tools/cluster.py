"""pacman-cluster: choose a committee's representatives for a set of tasks and write its manifest.

    pacman-cluster --family halfcheetah_vel --k 3 --epsilon 0.25 --out committees/cheetah
    pacman-cluster --tasks embeddings.npz --k 3 --epsilon 0.8 --method gradient --json

Leave out --k to get the smallest K that reaches --target coverage, or --epsilon to get the
smallest epsilon at which K members cover every task. The KMeans++ baseline's coverage on the same
instance is always shown beside the method's, since beating it is the point.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pacman_ros.committee import KMEANS, METHODS, build_cover
from pacman_ros.committee.budget import DEFAULT_MAX_MEMORY, Budget, format_size, parse_size
from pacman_ros.committee.choose import smallest_epsilon, smallest_k
from pacman_ros.committee.cover import NORMS, Cover
from pacman_ros.committee.directory import MANIFEST_NAME
from pacman_ros.committee.gea import DEFAULT_CANDIDATES
from pacman_ros.committee.kmeans import kmeans_cover
from pacman_ros.committee.manifest import ManifestError, TaskEntry, load_manifest, manifest_from_cover, write_manifest
from pacman_ros.committee.plot import plot_cover
from pacman_ros.tasks.family import SPLITS, TASK_SPLITS
from pacman_ros.tools.args import positive_float, positive_int

PLOT_NAME = "cover.png"


@dataclass
class TaskSet:
    """The tasks to cluster, wherever they came from."""

    family: str  # family name recorded in the manifest
    params: np.ndarray  # (n, d)
    ids: list[str]  # task ids, same order
    splits: list[str]  # "train" or "test" per task


class UsageError(Exception):
    """Bad arguments or input: reported in one line with exit code 2."""


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        tasks = _load_tasks(args)
        budget = Budget(max_memory=args.max_memory, max_seconds=args.max_seconds)
        cover = _cover(args, tasks, budget, progress=not args.json and sys.stderr.isatty())
        baseline = (
            cover
            if args.method == KMEANS
            else kmeans_cover(tasks.params, cover.k, cover.epsilon, args.norm, args.seed, budget)
        )
        written = _write(args, tasks, cover) if args.out else None
    except (UsageError, ValueError, ManifestError) as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
    except MemoryError:
        parser.exit(
            2,
            f"{parser.prog}: error: out of memory under --max-memory {format_size(args.max_memory)}; "
            "lower --max-memory (smaller chunks), pass fewer --candidates or use another --method\n",
        )
    summary = _summary(args, tasks, cover, baseline, written)
    if args.json:
        print(json.dumps(summary))
    else:
        _print_table(summary)
    return 0


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="pacman-cluster",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--tasks",
        type=Path,
        metavar="FILE.npz",
        help="array 'params' or 'embeddings' (n, d); optional 'names' (else 'names_v3') and 'split'",
    )
    src.add_argument("--family", metavar="NAME", help="a registered task family (see pacman_ros.tasks.registry)")
    p.add_argument("--split", choices=SPLITS, default="train", help="which tasks to cover (default train)")
    p.add_argument("--k", type=positive_int, help="committee size; omitted: the smallest K reaching --target")
    p.add_argument(
        "--epsilon", type=positive_float, help="cover radius; omitted: the smallest for full coverage with --k"
    )
    p.add_argument("--target", type=float, default=1.0, help="coverage target when --k is omitted (default 1.0)")
    p.add_argument(
        "--method", choices=METHODS, default="gia", help="gia (low d), gea, gradient (high d), kmeans; default gia"
    )
    p.add_argument("--norm", choices=NORMS, default="linf", help="distance (default linf, as in the paper)")
    p.add_argument(
        "--seed", type=int, default=0, help="seed for gradient, kmeans and gea's sampled candidates (default 0)"
    )
    p.add_argument(
        "--max-memory",
        type=_size,
        default=DEFAULT_MAX_MEMORY,
        metavar="SIZE",
        help=f"memory budget for the cover's arrays, e.g. 512MiB (default {format_size(DEFAULT_MAX_MEMORY)})",
    )
    p.add_argument(
        "--max-seconds", type=positive_float, metavar="S", help="time budget; over it: an error (default none)"
    )
    p.add_argument(
        "--candidates",
        type=positive_int,
        metavar="M",
        help="gea: sample M tasks as candidates (default all while the matrix fits --max-memory, else "
        f"{DEFAULT_CANDIDATES})",
    )
    p.add_argument("--device", default="cpu", help="gradient: torch device, e.g. cuda (default cpu)")
    p.add_argument(
        "--no-recentre",
        dest="recentre",
        action="store_false",
        help="gea, gradient: keep the method's own centres (default: move members to the midrange of their tasks "
        "and swap stranded ones while coverage rises; gea's members then need not be tasks)",
    )
    p.add_argument("--out", type=Path, metavar="DIR", help=f"write DIR/{MANIFEST_NAME} and DIR/{PLOT_NAME}")
    p.add_argument("--force", action="store_true", help="overwrite a committee whose members already have checkpoints")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    return p


def _size(text: str) -> int:
    try:
        value = parse_size(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    if value < 1 << 20:
        raise argparse.ArgumentTypeError(f"expected at least 1MiB; got {text}")
    return value


def _load_tasks(args: argparse.Namespace) -> TaskSet:
    tasks = _from_family(args.family, args.split) if args.family else _from_file(args.tasks, args.split)
    if not tasks.ids:
        raise UsageError(f"no tasks in split {args.split!r}")
    return tasks


def _from_family(name: str, split: str) -> TaskSet:
    from pacman_ros.tasks.registry import get_family  # tasks pull in their own data; only load them when asked

    family = get_family(name)
    chosen = [(t, s) for s in (TASK_SPLITS if split == "all" else (split,)) for t in family.tasks(s)]
    return TaskSet(
        family=family.name,
        params=np.stack([t.params for t, _ in chosen]) if chosen else np.zeros((0, 1)),
        ids=[t.task_id for t, _ in chosen],
        splits=[s for _, s in chosen],
    )


def _from_file(path: Path, split: str) -> TaskSet:
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {name: np.asarray(npz[name]) for name in npz.files}
    except (OSError, ValueError, EOFError) as err:
        raise UsageError(f"cannot read {path} as a .npz file without pickles: {err}") from None
    key = next((k for k in ("params", "embeddings") if k in arrays), None)
    if key is None:
        raise UsageError(f"{path}: expected an array 'params' or 'embeddings'; found {sorted(arrays)}")
    params = arrays[key][:, None] if arrays[key].ndim == 1 else arrays[key]
    if params.ndim != 2 or not np.issubdtype(params.dtype, np.number):
        raise UsageError(f"{path}: '{key}' must be a numeric (n,) or (n, d) array; got {params.dtype} {params.shape}")
    n = params.shape[0]
    names_key = next((k for k in ("names", "names_v3") if k in arrays), None)
    names = [str(x) for x in arrays[names_key]] if names_key else [f"task_{i:03d}" for i in range(n)]
    splits = [str(x) for x in arrays["split"]] if "split" in arrays else ["train"] * n
    family = str(arrays["family"]) if "family" in arrays else path.stem
    if len(names) != n or len(splits) != n:
        raise UsageError(f"{path}: '{names_key}' and 'split' must have one entry per row of '{key}' ({n})")
    if len(set(names)) != n:
        raise UsageError(f"{path}: task names must be unique")
    bad = sorted(set(splits) - set(TASK_SPLITS))
    if bad:
        raise UsageError(f"{path}: 'split' values must be 'train' or 'test'; got {bad}")
    keep = [i for i in range(n) if split == "all" or splits[i] == split]
    return TaskSet(
        family=family,
        params=params[keep].astype(np.float64),
        ids=[names[i] for i in keep],
        splits=[splits[i] for i in keep],
    )


def _cover(args: argparse.Namespace, tasks: TaskSet, budget: Budget, progress: bool) -> Cover:
    if args.k is None and args.epsilon is None:
        raise UsageError("give --k, --epsilon or both")
    if args.k is None:
        return smallest_k(
            tasks.params,
            args.epsilon,
            args.target,
            args.method,
            args.norm,
            args.seed,
            budget=budget,
            recentre=args.recentre,
        )[1]
    if args.epsilon is None:
        return smallest_epsilon(tasks.params, args.k, args.method, args.norm, args.seed, budget, args.recentre)[1]
    return build_cover(
        tasks.params,
        args.k,
        args.epsilon,
        args.method,
        args.norm,
        args.seed,
        budget,
        progress,
        args.candidates,
        args.device,
        args.recentre,
    )


def _write(args: argparse.Namespace, tasks: TaskSet, cover: Cover) -> dict[str, str]:
    out: Path = args.out
    if (out / MANIFEST_NAME).exists() and not args.force:
        try:
            trained = any(m.checkpoint for m in load_manifest(out).members)
        except ManifestError:
            trained = False
        if trained:
            raise UsageError(f"{out} holds a committee with trained members; choose another --out or pass --force")
    entries = [TaskEntry(i, p, s) for i, p, s in zip(tasks.ids, tasks.params, tasks.splits)]
    manifest = manifest_from_cover(cover, tasks.family, entries, args.method, args.seed)
    path = write_manifest(out, manifest)
    plot = plot_cover(
        out / PLOT_NAME,
        tasks.params,
        cover,
        title=f"{tasks.family}: {args.method}, "
        + f"K={cover.k}, epsilon={cover.epsilon:g} ({cover.norm}), coverage {cover.coverage:.1%}",
    )
    return {"manifest": str(path), "plot": str(plot)}


def _summary(
    args: argparse.Namespace, tasks: TaskSet, cover: Cover, baseline: Cover, written: dict[str, str] | None
) -> dict:
    n = len(tasks.ids)
    uncovered = set(cover.uncovered)
    return {
        "family": tasks.family,
        "split": args.split,
        "method": args.method,
        "norm": cover.norm,
        "k": cover.k,
        "epsilon": cover.epsilon,
        "n_tasks": n,
        "coverage": cover.coverage,
        "covered": [tasks.ids[i] for i in range(n) if i not in uncovered],
        "uncovered": [tasks.ids[i] for i in cover.uncovered],
        "clusters": [[tasks.ids[i] for i in members] for members in cover.memberships],
        "representatives": cover.representatives.tolist(),
        "baseline": {"method": "kmeans", "coverage": baseline.coverage},
        **(written or {"manifest": None, "plot": None}),
    }


def _print_table(s: dict) -> None:
    print(
        f"{s['family']} ({s['split']}, {s['n_tasks']} tasks): method {s['method']}, norm {s['norm']}, "
        f"K={s['k']}, epsilon={s['epsilon']:g}"
    )
    print(
        f"coverage {s['coverage']:.3f} ({len(s['covered'])}/{s['n_tasks']}); "
        f"KMeans++ baseline {s['baseline']['coverage']:.3f}"
    )
    print(f"{'member':>6}  {'tasks':>5}  {'representative':<28}  cluster")
    for k, (members, rep) in enumerate(zip(s["clusters"], s["representatives"])):
        shown = ", ".join(f"{x:.3f}" for x in rep[:3]) + (f", ... ({len(rep)}-d)" if len(rep) > 3 else "")
        listed = ", ".join(members[:6]) + (f", ... (+{len(members) - 6})" if len(members) > 6 else "")
        print(f"{k:>6}  {len(members):>5}  {shown:<28}  {listed}")
    print("uncovered: " + (", ".join(s["uncovered"]) if s["uncovered"] else "none"))
    if s["manifest"]:
        print(f"wrote {s['manifest']} and {s['plot']}")


if __name__ == "__main__":
    sys.exit(main())
