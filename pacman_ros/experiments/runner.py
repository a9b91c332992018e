"""Run an experiment's trials on Ray: a local, embedded Ray by default, or an existing cluster.

Ray schedules: each trial is one ray.remote task asking for its CPUs (and a GPU with device cuda), with
max_retries for a worker that dies; a retried trial resumes from its last saved state
(trial.py). Tasks get plain values only (the spec as a dict, names, a path): every trial
reads and writes the experiment directory, the one place results land, so the driver and the workers
must share it (one machine, or a shared filesystem on a cluster). A second run on the same directory
skips finished trials and resumes unfinished ones.

The local Ray stays on this machine: node address 127.0.0.1, no dashboard, usage statistics off.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pacman_ros.experiments.spec import ExperimentSpec, spec_from_doc
from pacman_ros.experiments.trial import (
    ERROR_NAME,
    RESULT_NAME,
    TRIALS_DIR,
    Trial,
    read_result,
    run_trial,
    running_progress,
    trial_dir,
    trials_of,
)

SPEC_NAME = "spec.json"  # the spec an experiment directory was made with (a rerun must match it)
CONNECT_TIMEOUT_S = 20.0  # how long joining a cluster may take before the run gives up with an error
STOP_TIMEOUT_S = 60.0  # how long interrupted trials may take to save (a resume state of a long run: seconds)
PROGRESS_S = 10.0  # how often the progress bar re-reads the running trials' member steps


class ExperimentError(RuntimeError):
    """The experiment cannot run (a directory of another spec, a Ray that does not answer, failed trials)."""


class ExperimentInterrupted(ExperimentError):
    """Ctrl-C: the running trials were stopped after saving; a rerun resumes them."""


LOOPBACK_ONLY = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"  # "0": Ray's no-cluster mode, its node address stays loopback
WORKER_NICENESS = "RAY_worker_niceness"  # read by the raylet; its default, 15, starves trials beside other work


def ray_environment(local: bool = False) -> None:
    """Before Ray loads: no usage statistics; for a ``local`` Ray also its no-cluster mode. Ray reads both only
    from the environment, when it is imported (its worker processes inherit them).

    Without the second, ``ray.init(_node_ip_address="127.0.0.1")`` still registers the node under the host's
    own address (Ray turns a loopback address into a "remotely reachable" one), so workers would talk over
    it; with it every Ray process is addressed at 127.0.0.1. Named for macOS and Windows, where it is Ray's
    default; on Linux it is the same switch.

    A local Ray's trials also run at the driver's priority, not at the nice 15 Ray gives its workers: beside any
    other work at the default priority a nice-15 trial gets a few per cent of a core (the smoke experiment took
    20 s alone and more than 280 s beside three busy loops). Either variable, where the user set it, stands."""
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    if local:
        os.environ.setdefault(LOOPBACK_ONLY, "0")
        os.environ.setdefault(WORKER_NICENESS, "0")


def _probe(address: str, timeout: float) -> None:
    """A TCP connect to host:port, so an address nobody answers on fails fast and clearly."""
    target = address.removeprefix("ray://")
    host, _, port = target.rpartition(":")
    if not host or not port.isdigit():
        return  # "auto" or a form Ray resolves itself: the join's own timeout guards it
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as err:
        raise ExperimentError(f"no Ray cluster answers at {address}: {err}") from None


def start_ray(address: str | None = None, num_cpus: int | None = None, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """Join the cluster at ``address`` (or $RAY_ADDRESS); without one, start a local Ray on this machine."""
    address = address or os.environ.get("RAY_ADDRESS") or None
    ray_environment(local=address is None)
    import ray

    if address is None:
        ray.init(num_cpus=num_cpus, include_dashboard=False, _node_ip_address="127.0.0.1", log_to_driver=False)
        if (node := ray.util.get_node_ip_address()) != "127.0.0.1":  # ray imported before ray_environment ran
            ray.shutdown()
            raise ExperimentError(
                f"the local Ray registered its node at {node}, not 127.0.0.1: start it with start_ray before "
                f"anything imports ray, or set {LOOPBACK_ONLY}=0 in the environment"
            )
        return
    _probe(address, timeout / 2)
    failure: list[BaseException] = []

    def join() -> None:
        try:
            ray.init(address=address, log_to_driver=False)
        except Exception as err:  # whatever Ray raises, the user needs its message
            failure.append(err)

    joiner = threading.Thread(target=join, name="ray-join", daemon=True)
    joiner.start()
    joiner.join(timeout)
    if joiner.is_alive():
        raise ExperimentError(f"Ray at {address} did not answer within {timeout:.0f} s")
    if failure:
        raise ExperimentError(f"cannot join the Ray cluster at {address}: {failure[0]}")


def prepare_directory(spec: ExperimentSpec, out: Path, write: bool = True) -> None:
    """Record the spec in ``out`` (unless not ``write``); refuse a directory holding an experiment of another spec.

    A spec that only adds arms or seeds to the recorded one extends it: its finished trials stay valid."""
    doc = json.loads(json.dumps(spec.to_doc()))
    path = out / SPEC_NAME
    if path.exists():
        held = _with_defaults(json.loads(path.read_text()))
        if held == doc:
            return
        if not _extends(doc, held):
            differs = sorted(k for k in doc if held.get(k) != doc[k])
            raise ExperimentError(
                f"{out} holds an experiment of another spec (field(s) {', '.join(differs)} differ; adding arms or "
                "seeds is allowed, changing or removing them is not): use another --out"
            )
    if write:
        out.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(doc, indent=1))


def _stop(refs: dict[Any, Trial]) -> None:
    """Ctrl-C: cancel every unfinished trial; a running one gets KeyboardInterrupt in its worker, where
    training saves its checkpoints and resume state before it ends (given STOP_TIMEOUT_S to do so)."""
    import ray

    for ref in refs:
        ray.cancel(ref)
    ray.wait(list(refs), num_returns=len(refs), timeout=STOP_TIMEOUT_S)


def _extends(doc: dict[str, Any], held: dict[str, Any]) -> bool:
    """Whether ``doc`` is ``held`` with arms or seeds added and nothing else changed."""
    rest = [{k: v for k, v in d.items() if k not in ("arms", "seeds")} for d in (doc, held)]
    arms, seeds = held.get("arms", []), held.get("seeds", [])
    return rest[0] == rest[1] and all(a in doc["arms"] for a in arms) and set(seeds) <= set(doc["seeds"])


def _with_defaults(held: dict[str, Any]) -> dict[str, Any]:
    """A recorded spec with every field a later version added at its default (an older spec.json still matches
    the same YAML), or as recorded when it does not read as a spec."""
    try:
        return json.loads(json.dumps(spec_from_doc(held).to_doc()))
    except (KeyError, TypeError, ValueError):
        return held


def select_trials(spec: ExperimentSpec, names: Sequence[str] | None) -> list[Trial]:
    """The spec's trials named in ``names`` (all of them for None), in the spec's order; ExperimentError
    naming the valid names for one the spec does not have."""
    trials = trials_of(spec)
    if names is None:
        return trials
    unknown = sorted(set(names) - {t.name for t in trials})
    if unknown:
        raise ExperimentError(
            f"no such trial(s) in this spec: {', '.join(unknown)}; its trials are {', '.join(t.name for t in trials)}"
        )
    return [t for t in trials if t.name in names]


def reference_of(spec: ExperimentSpec, trial: Trial) -> Trial | None:
    """The trial whose CPU seconds ``trial``'s budget is (its arm's cpu_seconds_of at the same seed), if any."""
    arm = next((a for a in spec.arms if a.name == trial.arm), None)
    return None if arm is None or arm.cpu_seconds_of is None else Trial(arm.cpu_seconds_of, trial.seed)


def check_references(spec: ExperimentSpec, out: Path, trials: Sequence[Trial]) -> None:
    """Refuse, before anything runs, a trial whose CPU budget is another trial's CPU seconds when that trial has
    neither finished nor is to run now."""
    names = {t.name for t in trials}
    for trial in trials:
        reference = reference_of(spec, trial)
        if reference is None or reference.name in names or read_result(out, trial) is not None:
            continue
        if read_result(out, reference) is None:
            raise ExperimentError(
                f"{trial.name} trains for as many CPU seconds as {reference.name}, which has not finished: run "
                f"{reference.name} first, or with it"
            )


def pending_trials(out: Path, trials: Sequence[Trial]) -> list[Trial]:
    """Those of ``trials`` that have not finished in ``out``: none means no Ray to start."""
    return [t for t in trials if read_result(out, t) is None]


def run_trials(
    spec: ExperimentSpec, out: Path, device: str = "cpu", progress: bool = True, names: Sequence[str] | None = None
) -> None:
    """Every unfinished trial on Ray, or those of them in ``names`` (Ray must be started); ``finished_trials``
    reads what they wrote. A trial on another's CPU seconds starts once that one has finished."""
    import ray

    trials = select_trials(spec, names)
    pending = pending_trials(out, trials)
    check_references(spec, out, pending)
    gpus = 1 if device.startswith("cuda") else 0
    task = ray.remote(run_trial)
    started = time.time()  # before any trial can start: the progress shows trials started from here on
    refs: dict[Any, Trial] = {}

    def submit(t: Trial) -> None:
        options = {"num_cpus": spec.cpus_per_trial, "num_gpus": gpus, "max_retries": spec.max_retries}
        refs[task.options(name=f"trial {t.name}", **options).remote(spec.to_doc(), t.arm, t.seed, str(out), device)] = t

    waiting = [t for t in pending if (r := reference_of(spec, t)) is not None and read_result(out, r) is None]
    for t in pending:
        if t not in waiting:
            submit(t)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(trials), initial=len(trials) - len(pending), unit="trial", desc="pacman-experiment",
                   file=sys.stderr)  # fmt: skip
    failed = []
    try:
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1, timeout=PROGRESS_S if bar is not None else None)
            if bar is not None:  # the running trials' member steps: a trial can take an hour
                bar.set_postfix_str(running_progress(spec, out, refs.values(), started), refresh=True)
            for ref in ready:
                t = refs.pop(ref)
                try:
                    ray.get(ref)
                except ray.exceptions.RayError as err:
                    failed.append(_failure(t, err, out))
                if bar is not None:
                    bar.update(1)
                for w in [w for w in waiting if reference_of(spec, w) == t]:
                    waiting.remove(w)
                    if read_result(out, t) is None:
                        failed.append(f"{w.name}: not started, {t.name} (whose CPU seconds it trains for) failed")
                    else:
                        submit(w)
    except KeyboardInterrupt:
        _stop(refs)
        raise ExperimentInterrupted(
            f"interrupted: {len(refs)} unfinished trial(s) kept their work; the same command resumes them"
        ) from None
    finally:
        if bar is not None:
            bar.close()
    if failed:
        raise ExperimentError("trial(s) failed (rerun to resume them):\n  " + "\n  ".join(failed))


def _failure(trial: Trial, err: Exception, out: Path) -> str:
    """One line for a failed trial: the exception the trial raised (not Ray's wrapper), and where its traceback is."""
    cause = getattr(err, "cause", None) or err
    text = str(cause).strip()
    line = f"{type(cause).__name__}: {text.splitlines()[0]}" if text else type(cause).__name__
    log = trial_dir(out, trial) / ERROR_NAME
    return f"{trial.name}: {line}" + (f" (traceback: {log})" if log.exists() else "")


def retired_trials(spec: ExperimentSpec, out: Path) -> list[dict[str, Any]]:
    """Finished trials in ``out`` of arms the spec no longer has (an arm withdrawn from a comparison, its
    directory kept): no comparison uses them, but the pick of the trial to ship weighs them, and a committee
    shipped from one stays traceable in the report."""
    current = {t.name for t in trials_of(spec)}
    return [
        json.loads(path.read_text())
        for path in sorted((out / TRIALS_DIR).glob(f"*/{RESULT_NAME}"))
        if path.parent.name not in current
    ]


def finished_trials(spec: ExperimentSpec, out: Path) -> tuple[list[dict[str, Any]], list[str]]:
    """The results of the spec's finished trials in ``out``, and the names of those not finished."""
    results, missing = [], []
    for t in trials_of(spec):
        result = read_result(out, t)
        if result is None:
            missing.append(t.name)
        else:
            results.append(result)
    return results, missing
