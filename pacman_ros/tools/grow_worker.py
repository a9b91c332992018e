"""The grow worker: fine-tune the nearest member on a task outside the cover, gate it, add it as member K.

    python -m pacman_ros.tools.grow_worker --committee committees/cheetah --request-id r1 --params 1.5 --steps 20000

The graph's grow node spawns it and reads its stdout: one JSON object per line, flushed, and nothing else
(logs go to stderr): start, progress after each saved chunk, gate, then added or refused (exit 0). Bad input
(a task the family refuses, a read-only or unloadable committee, a bad flag) is one line on stderr, an error
event, exit 2, and nothing written into the committee. Killed at any moment, it leaves the committee loadable;
run again with the same request id, it resumes from the last chunk saved in <committee>/growth/<request id>/,
and a request that was added already reports added again.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import shutil
import sys
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from pacman_ros.committee.directory import checkpoint_path, training_state_path
from pacman_ros.committee.growth import GrowthError, add_member, check_writable, staging_dir
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.tasks.registry import get_family
from pacman_ros.tools.args import positive_int

PROG = "grow_worker"
EXIT_REFUSED = 2


def emit(event: str, **fields: Any) -> None:
    """One event on stdout, flushed at once: the node acts on each line as it comes."""
    print(json.dumps({"event": event, **fields}), flush=True)


def refuse(reason: str) -> NoReturn:
    """Bad input: one line on stderr, the error event on stdout, exit 2."""
    reason = " ".join(reason.split())
    print(f"{PROG}: error: {reason}", file=sys.stderr, flush=True)
    emit("error", reason=reason)
    raise SystemExit(EXIT_REFUSED)


class _Parser(argparse.ArgumentParser):
    """A refused flag as every other refusal of the worker: one line and an error event, not argparse's usage."""

    def error(self, message: str) -> NoReturn:
        refuse(message)


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number; got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number; got {text}")
    return value


def parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=f"python -m pacman_ros.tools.{PROG}",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("\n\n", 1)[1],
    )
    p.add_argument("--committee", required=True, type=Path, help="committee directory to grow")
    p.add_argument("--request-id", required=True, help="names the request and its staging folder; reuse it to resume")
    task = p.add_mutually_exclusive_group(required=True)
    task.add_argument("--task-id", help="the task, by the family's id (e.g. vel_1.500)")
    task.add_argument("--params", type=_finite, nargs="+", metavar="P", help="the task, by its parameters")
    p.add_argument("--steps", type=positive_int, required=True, help="env steps to fine-tune the candidate")
    p.add_argument("--seed", type=int, default=0, help="seed of the fine-tuning and the gate's episodes (default 0)")
    p.add_argument("--episodes", type=positive_int, default=5, help="gate episodes per member (default 5)")
    p.add_argument(
        "--margin", type=_finite, default=0.0, help="the candidate's mean return must beat the incumbent's by more"
    )
    p.add_argument("--threads", type=positive_int, default=1, help="torch threads (default 1)")
    p.add_argument("--save-every", type=positive_int, help="env steps per saved chunk (default steps/5, at most 1000)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:  # everything a refusal needs, before torch is imported or anything is written
        manifest = load_manifest(args.committee)
        family = get_family(manifest.family)
        task = family.resolve(task_id=args.task_id or "", params=args.params)
        check_writable(args.committee)
        staging = staging_dir(args.committee, args.request_id)
        added = next((m for m in manifest.members if m.grow_request == args.request_id), None)
        if added is not None and not np.array_equal(added.representative, task.params):
            raise GrowthError(f"request id {args.request_id!r}: added member {added.index} for another task already")
        grown_from = None if added is None else added.grown_from
        nearest = manifest.members[manifest.select(task.params).member if grown_from is None else grown_from]
        if nearest.checkpoint is None:
            raise GrowthError(f"members[{nearest.index}].checkpoint: none (an ONNX member), nothing to fine-tune")
        incumbent = checkpoint_path(args.committee, nearest)
    except (ValueError, GrowthError, OSError) as err:  # ManifestError, DescriptorError are ValueErrors
        refuse(str(err))
    import torch  # after the refusals: they answer in a second, without torch

    from pacman_ros.rl.grow import gate, grow_candidate, start_progress

    torch.set_num_threads(args.threads)
    try:
        progress = start_progress(staging, nearest.index, task, args.steps, args.seed)
        emit(
            "start",
            request=args.request_id,
            task_id=task.task_id,
            params=task.params.tolist(),
            nearest=nearest.index,
            steps=args.steps,
            resumed_from=args.steps if added is not None else progress.steps,
        )
        if added is not None:  # a run killed after adding it: say so again, and clear its staging
            _clear(staging)
            emit("added", member=added.index)
            return 0
        _log(
            f"request {args.request_id}: fine-tuning member {nearest.index} on {task.task_id} for {args.steps} steps"
            + (f", resuming at {progress.steps}" if progress.steps else "")
        )
        if not training_state_path(incumbent).is_file():
            _log(f"member {nearest.index} has no training state: the candidate's critics start afresh")
        candidate = grow_candidate(
            incumbent,
            family,
            task,
            staging,
            progress,
            args.save_every,
            args.threads,
            on_progress=lambda done, total: emit("progress", steps=done, of=total),
        )
        result = gate(candidate, incumbent, family, task, args.episodes, args.seed, args.margin)
        emit(
            "gate",
            candidate=result.candidate,
            incumbent=result.incumbent,
            margin=result.margin,
            episodes=args.episodes,
            seeds=result.seeds,
            passed=result.passed,
        )
        if result.passed:
            k = add_member(args.committee, candidate, task.params, task.task_id, nearest.index, args.request_id)
            _clear(staging)
            emit("added", member=k)
        else:
            _clear(staging)
            emit(
                "refused",
                reason=f"the candidate's mean return {result.candidate:.6g} is not above the incumbent member "
                f"{nearest.index}'s {result.incumbent:.6g} + margin {result.margin:g} over {args.episodes} episodes",
            )
    except (ValueError, GrowthError, OSError) as err:  # CheckpointError, ManifestError are ValueErrors
        refuse(str(err))
    return 0


def _clear(staging: Path) -> None:
    """Remove a finished request's staging folder, and growth/ with it once empty."""
    shutil.rmtree(staging, ignore_errors=True)
    with contextlib.suppress(OSError):  # another request still stages there
        staging.parent.rmdir()


def _log(line: str) -> None:
    print(f"{PROG}: {line}", file=sys.stderr, flush=True)


if __name__ == "__main__":
    sys.exit(main())
