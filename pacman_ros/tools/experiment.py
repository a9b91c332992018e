"""pacman-experiment: the seed's comparisons as one command, its trials on Ray, resumable.

    pacman-experiment experiments/smoke.yaml --out out/smoke
    pacman-experiment experiments/halfcheetah_vel.yaml --out out/cheetah --address 10.0.0.5:6379 --device cuda
    pacman-experiment experiments/halfcheetah_vel_layernorm.yaml --out out/ln --report --baseline out/cheetah
    pacman-experiment experiments/halfcheetah_vel.yaml --out out/cheetah --trials pacman-seed1 single-seed1
    pacman-experiment out/cheetah/results.json --out out/cheetah --report     # the report again, from results.json

Every arm x seed of the spec is one trial, a committee directory trained by pacman-train's code, then
evaluated zero-shot and few-shot. Results land in --out: results.json, results.md and plots. Without
--address (or RAY_ADDRESS) a local Ray starts on this machine's cores; with one, the run joins that
cluster. Run again on the same --out to skip finished trials and resume unfinished ones (with none
left, no Ray starts); --report writes results and plots from the trials finished so far, without running
any (while a run goes on, too).
Exit codes: 0 done, 1 trials failed (rerun to resume them), 2 a bad spec or arguments, a directory of
another spec, or a Ray cluster that does not answer (nothing changed), 130 Ctrl-C (trials saved first).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from pacman_ros.experiments.baseline import load_baseline, write_baseline_report
from pacman_ros.experiments.report import write_report
from pacman_ros.experiments.runner import (
    ExperimentError,
    ExperimentInterrupted,
    check_references,
    finished_trials,
    pending_trials,
    prepare_directory,
    retired_trials,
    run_trials,
    select_trials,
    start_ray,
)
from pacman_ros.experiments.spec import SpecError, load_spec, spec_from_doc
from pacman_ros.tools.args import positive_int


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="pacman-experiment",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("\n\n", 1)[1],
    )
    p.add_argument(
        "spec",
        help="experiment spec (YAML; docs/experiments.md), or with --report a results.json, whose recorded spec and "
        "trials the report is rebuilt from (a report written by an earlier version, the same numbers)",
    )
    p.add_argument("--out", required=True, help="experiment directory (created, or resumed)")
    p.add_argument("--address", help="join this Ray cluster (default: $RAY_ADDRESS, else a local Ray)")
    p.add_argument("--num-cpus", type=positive_int, help="CPUs of the local Ray (default: all cores)")
    p.add_argument("--device", default="cpu", help="cpu or cuda: with cuda every trial asks Ray for a GPU")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object (no progress bar)")
    p.add_argument(
        "--report",
        action="store_true",
        help="only write results and plots from the trials finished so far (no Ray; names the missing ones)",
    )
    p.add_argument(
        "--trials",
        nargs="+",
        metavar="NAME",
        help="run only these of the spec's trials (ARM-seedS, e.g. pacman-seed1 single-seed1; the order stays the "
        "spec's); the report still covers every finished trial",
    )
    p.add_argument(
        "--baseline",
        metavar="DIR",
        help="also compare with this experiment directory, trial by trial (arm and seed): baseline.md and "
        "baseline_curves.png, for a learner change measured on the same arms, seeds and budget",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if args.device != "cpu" and not args.device.startswith("cuda"):
        p.exit(2, f"pacman-experiment: error: --device must be cpu or cuda[:n]; got {args.device!r}\n")
    if args.spec.endswith(".json"):
        return _from_results(p, args)
    try:
        spec = load_spec(args.spec)
    except SpecError as err:
        p.exit(2, f"pacman-experiment: error: {args.spec}: {err}\n")
    out = Path(args.out)
    try:
        prepare_directory(spec, out, write=False)  # a directory of another spec: refused before Ray starts
        if args.report and not out.is_dir():
            raise ExperimentError(f"{out}: no such experiment directory")
        baseline = None if args.baseline is None else load_baseline(spec, Path(args.baseline))
        trials = select_trials(spec, args.trials)
        check_references(spec, out, trials)  # refused before Ray starts: an unknown trial name, or a trial on
        # the CPU seconds of one that has not finished and is not to run
        to_run = [] if args.report else pending_trials(out, trials)
        if to_run:  # a rerun of a finished experiment writes its report without a Ray cluster
            start_ray(args.address, args.num_cpus)
    except ExperimentError as err:
        p.exit(2, f"pacman-experiment: error: {err}\n")
    if not args.report:
        try:
            prepare_directory(spec, out)
            if to_run:
                run_trials(spec, out, args.device, progress=not (args.no_progress or args.json), names=args.trials)
            else:
                print("pacman-experiment: every trial has finished: the report only", file=sys.stderr)
        except ExperimentInterrupted as err:
            p.exit(130, f"pacman-experiment: {err}\n")
        except ExperimentError as err:
            p.exit(1, f"pacman-experiment: error: {err}\n")
    results, missing = finished_trials(spec, out)
    files = write_report(spec, out, results, missing, retired_trials(spec, out))
    if baseline is not None:
        files += write_baseline_report(spec, out, results, baseline, Path(args.baseline))
    if args.json:
        summary = {"directory": str(out), "trials": len(results), "missing": missing}
        print(json.dumps(summary | {"files": [str(f) for f in files]}))
    else:
        print((out / "results.md").read_text())
        if baseline is not None:
            print((out / "baseline.md").read_text())
        print("written: " + ", ".join(str(f) for f in files))
    return 0


def _from_results(p: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    """--report from a results.json: its spec and finished trials as recorded, no trial directory read."""
    if not args.report:
        p.exit(2, "pacman-experiment: error: a results.json is read only with --report\n")
    try:
        doc = json.loads(Path(args.spec).read_text())
        spec = spec_from_doc(doc["spec"])
        results, missing = doc["trials"], doc.get("missing", [])
    except (OSError, ValueError, KeyError, TypeError) as err:
        p.exit(2, f"pacman-experiment: error: {args.spec}: not a readable results.json ({err})\n")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    files = write_report(spec, out, results, missing)  # retired trials are named there, not held: not weighed
    print("written: " + ", ".join(str(f) for f in files))
    return 0


if __name__ == "__main__":
    sys.exit(main())
