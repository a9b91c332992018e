"""One trial of an experiment: train an arm's committee for one seed, evaluate it, write result.json.

A trial is a normal committee directory, trained by train_committee (the code of pacman-train), under
<experiment>/trials/<arm>-seed<seed>/. Beside the committee it holds
    attempts.jsonl   one line per start of the trial: its process id and the member step it started at
                     (above 0: it resumed a run a dead worker left behind)
    result.json      written last and atomically: its presence marks the trial finished
    error.log        the traceback of the last start, if it failed (removed when the trial starts again)
Run twice, a trial resumes: training continues exactly from the last saved state (resume.py), and
the evaluation, which is cheap next to training, runs again. The few-shot baseline "SAC from scratch"
is a trial of its own per seed (<experiment>/trials/scratch-seed<seed>/, one committee per task and budget).
"""

from __future__ import annotations

import json
import os
import platform
import threading
import time
import traceback
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from pacman_ros.committee import KMEANS
from pacman_ros.committee.cover import pairwise_distance
from pacman_ros.committee.directory import RESUME_NAME, atomic_write
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.experiments.spec import SCRATCH, SINGLE, ArmSpec, ExperimentSpec, spec_from_doc
from pacman_ros.rl.evaluate import evaluate_committee, few_shot, summarize
from pacman_ros.rl.resume import ResumeError, read_resume_doc
from pacman_ros.rl.sac_config import SACConfig, finetune_learning_starts
from pacman_ros.rl.trainer import train_committee
from pacman_ros.rl.training_log import read_training_log
from pacman_ros.tasks.family import Task, TaskFamily
from pacman_ros.tasks.registry import get_family

LOAD_SAMPLE_S = 30.0  # how often a trial samples the machine's load average while it trains
CPUINFO = Path("/proc/cpuinfo")
# The CPU flags that decide which matmul kernels oneDNN/MKL (x86) or the ARM libraries run, and so how many
# steps a CPU second buys: AVX2/FMA, AVX-512 (foundation, VNNI, BF16, FP16), AVX-VNNI and AMX on x86; BF16, I8MM
# and SVE on ARM. A trial records those its CPU has (machine_record).
MATMUL_FLAGS = frozenset(
    "avx2 fma avx512f avx512_vnni avx512_bf16 avx512_fp16 avx_vnni amx_tile amx_bf16 amx_int8 amx_fp16".split()
    + "bf16 i8mm sve sve2".split()
)
TRIALS_DIR = "trials"
RESULT_NAME = "result.json"
ATTEMPTS_NAME = "attempts.jsonl"
ERROR_NAME = "error.log"
SINGLE_MARGIN = 1e-6  # the single arm's ball: the farthest training task's distance, widened by this fraction


@dataclass(frozen=True)
class Trial:
    """One arm (or the scratch baseline) at one seed."""

    arm: str
    seed: int

    @property
    def name(self) -> str:
        return f"{self.arm}-seed{self.seed}"


def trials_of(spec: ExperimentSpec) -> list[Trial]:
    """Every trial of a spec, seed by seed: each arm, then the scratch baseline when few-shot asks for it.

    Seed-major, because trials start in this order: an experiment stopped part-way has whole seeds to compare
    (every arm at seed 0) rather than every seed of the first arm and nothing to set against it."""
    scratch = [SCRATCH] if spec.few_shot is not None and spec.few_shot.scratch else []
    return [Trial(name, seed) for seed in spec.seeds for name in [arm.name for arm in spec.arms] + scratch]


def trial_dir(out: Path, trial: Trial) -> Path:
    return out / TRIALS_DIR / trial.name


def read_result(out: Path, trial: Trial) -> dict[str, Any] | None:
    """A finished trial's result.json, or None while it has not finished."""
    path = trial_dir(out, trial) / RESULT_NAME
    return json.loads(path.read_text()) if path.exists() else None


def _write_json(path: Path, doc: Any) -> None:
    atomic_write(path, json.dumps(doc, indent=1, allow_nan=False).encode())


def _record_attempt(directory: Path) -> int:
    """Append this start to attempts.jsonl; returns the member step training restarts from."""
    directory.mkdir(parents=True, exist_ok=True)
    start = 0
    if (directory / RESUME_NAME).exists():
        start = int(min(read_resume_doc(directory / RESUME_NAME)["steps"]))
    with open(directory / ATTEMPTS_NAME, "a") as f:
        f.write(json.dumps({"pid": os.getpid(), "start_step": start, "time": time.time()}) + "\n")
    return start


def read_attempts(directory: Path) -> list[dict[str, Any]]:
    path = directory / ATTEMPTS_NAME
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def running_progress(spec: ExperimentSpec, out: Path, trials: Iterable[Trial], since: float) -> str:
    """ "<trial> <member steps>/<budget>" for each committee trial started at or after ``since`` (a wall-clock
    time) and not finished, from its last save: what a progress bar shows between trials that take hours."""
    arms = {a.name: a for a in spec.arms}
    shown = []
    for trial in trials:
        directory = trial_dir(out, trial)
        attempts = read_attempts(directory)
        if trial.arm not in arms or not attempts or attempts[-1]["time"] < since or read_result(out, trial):
            continue
        try:
            steps = int(min(read_resume_doc(directory / RESUME_NAME)["steps"]))
        except ResumeError:  # not saved yet (or being replaced): the trial has only begun
            steps = 0
        shown.append(f"{trial.name} {steps:,}/{spec.member_steps(arms[trial.arm]):,}")
    return ", ".join(shown)


def _sac_config(spec: ExperimentSpec, seed: int, device: str, learning_starts: int | None = None) -> SACConfig:
    """The spec's SAC settings, with the trial's device, threads (its CPUs) and seed."""
    settings = spec.sac | ({} if learning_starts is None else {"learning_starts": learning_starts})
    return SACConfig(**settings, device=device, threads=spec.cpus_per_trial, seed=seed)


def cover_settings(spec: ExperimentSpec, arm: ArmSpec, family: TaskFamily) -> tuple[int, float, str]:
    """(K, epsilon, cover method) of an arm; 'single' is K=1 KMeans (the mean) with a ball holding every task."""
    if arm.method != SINGLE:
        return arm.k, arm.epsilon, arm.method
    params = family.params_matrix("train")
    radius = float(pairwise_distance(params, params.mean(0, keepdims=True), spec.norm).max())  # type: ignore[arg-type]
    return 1, max(radius * (1 + SINGLE_MARGIN), 1e-9), KMEANS


def few_shot_tasks(spec: ExperimentSpec, family: TaskFamily) -> list[Task]:
    """The first few held-out tasks, then the spec's extra ones (out-of-cover tasks, typically)."""
    assert spec.few_shot is not None
    tasks = family.tasks("test")[: spec.few_shot.tasks]
    return tasks + [family.get_task(t) for t in spec.few_shot.task_ids if t not in {x.task_id for x in tasks}]


def _finetune_starts(spec: ExperimentSpec, steps: int) -> int:
    assert spec.few_shot is not None
    return finetune_learning_starts(steps, spec.few_shot.learning_starts)


def run_trial(spec_doc: dict[str, Any], arm: str, seed: int, out: str, device: str = "cpu") -> str:
    """Train (or resume), evaluate and write one trial's result.json; returns its path. Plain arguments only:
    this is what a Ray worker runs."""
    spec = spec_from_doc(spec_doc)
    trial = Trial(arm, seed)
    directory = trial_dir(Path(out), trial)
    _record_attempt(directory)
    (directory / ERROR_NAME).unlink(missing_ok=True)
    try:
        if arm == SCRATCH:
            result = _scratch(spec, seed, directory, device)
        else:
            result = _arm_trial(spec, next(a for a in spec.arms if a.name == arm), seed, directory, device)
    except Exception:  # the summary names the error; the file says where it came from
        atomic_write(directory / ERROR_NAME, traceback.format_exc().encode())
        raise
    result |= {"arm": arm, "seed": seed, "attempts": read_attempts(directory)}
    _write_json(directory / RESULT_NAME, result)
    return str(directory / RESULT_NAME)


class TrialError(RuntimeError):
    """A trial that cannot start: the arm whose CPU seconds it should match has not recorded them."""


def cpu_budget(spec: ExperimentSpec, arm: ArmSpec, seed: int, out: Path) -> tuple[float, str] | None:
    """An arm's CPU budget at ``seed`` and where it comes from (None: a step budget). ``cpu_seconds_of`` reads
    the reference trial's recorded CPU seconds; a reference trained before they were recorded gives its training
    wall seconds, if it trained in one start from step 0 on one torch thread (an upper bound of its CPU seconds:
    a loaded machine's wall clock runs ahead of the CPU time), and the source says so."""
    if arm.cpu_seconds is not None:
        return arm.cpu_seconds, "the spec's cpu_seconds"
    if arm.cpu_seconds_of is None:
        return None
    reference = Trial(arm.cpu_seconds_of, seed)
    result = read_result(out, reference)
    if result is None:
        raise TrialError(f"{arm.name}-seed{seed} needs {reference.name}'s CPU seconds: run {reference.name} first")
    if result.get("cpu_seconds") is not None:
        return float(result["cpu_seconds"]), f"the CPU seconds {reference.name} trained for"
    attempts = result.get("attempts") or []
    if len(attempts) == 1 and attempts[0].get("start_step") == 0 and spec.cpus_per_trial == 1:
        return float(result["train_seconds_this_attempt"]), (
            f"the training wall seconds of {reference.name}, which predates CPU records (one torch thread: an "
            "upper bound of its CPU seconds)"
        )
    raise TrialError(
        f"{arm.name}-seed{seed}: {reference.name} recorded no CPU seconds and resumed part-way, so its training time "
        f"is not known; run {reference.name} again in a new directory"
    )


def cpu_description(cpuinfo: str) -> tuple[str | None, list[str]]:
    """The CPU's model name and, sorted, those of its flags in MATMUL_FLAGS, from the text of /proc/cpuinfo
    (the first processor's "model name" and "flags" lines on x86, "Features" on ARM). None: no model line."""
    model: str | None = None
    flags: set[str] | None = None
    for line in cpuinfo.splitlines():
        key, _, value = line.partition(":")
        key = key.strip()
        if key == "model name" and model is None:
            model = value.strip()
        elif key in ("flags", "Features") and flags is None:
            flags = set(value.split()) & MATMUL_FLAGS
    return model, sorted(flags or ())


def machine_record(threads: int) -> dict[str, Any]:
    """What the trial ran on: the CPU model, its flags that change matmul speed (MATMUL_FLAGS; [] where the
    CPU has none of them or /proc/cpuinfo cannot be read), the core count, torch's version, the torch threads and
    the process's niceness.
    The matmul dtype the learner used is added by the trial."""
    import torch

    try:
        model, flags = cpu_description(CPUINFO.read_text())
    except OSError:
        model, flags = None, []
    return {
        "cpu_model": model or platform.processor() or platform.machine(),
        "cpu_flags": flags,
        "cpu_count": os.cpu_count(),
        "torch": torch.__version__,
        "threads": threads,
        "niceness": os.nice(0),  # a trial at a low priority trains slowly beside other work (runner.ray_environment)
    }


class LoadSampler:
    """The machine's 1-minute load average sampled every LOAD_SAMPLE_S while a trial trains: how busy the
    machine was beside it (wall time grows with load; CPU seconds per step grow too, by less: docs/experiments.md)."""

    def __init__(self) -> None:
        self.samples: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="load-sampler", daemon=True)

    def _run(self) -> None:
        while True:
            self.samples.append(round(os.getloadavg()[0], 2))
            if self._stop.wait(LOAD_SAMPLE_S):
                return

    def __enter__(self) -> LoadSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.samples.append(round(os.getloadavg()[0], 2))

    def summary(self) -> dict[str, Any]:
        s = self.samples
        return {"min": min(s), "mean": round(sum(s) / len(s), 2), "max": max(s), "samples": len(s)}


def _arm_trial(spec: ExperimentSpec, arm: ArmSpec, seed: int, directory: Path, device: str) -> dict[str, Any]:
    family = get_family(spec.family)
    k, epsilon, method = cover_settings(spec, arm, family)
    budget = cpu_budget(spec, arm, seed, directory.parent.parent)
    start = time.perf_counter()
    with LoadSampler() as load:
        report = train_committee(
            spec.family,
            k,
            epsilon,
            method,
            spec.member_steps(arm),
            directory,
            seed=seed,
            norm=spec.norm,
            config=_sac_config(spec, seed, device),
            save_every=spec.save_every,
            progress=False,
            cpu_seconds=None if budget is None else budget[0],
        )
    train_s = time.perf_counter() - start
    ev = spec.evaluation
    zero_shot = {}
    for split in ev.splits:
        ids = [t.task_id for t in family.tasks(split)[: ev.max_tasks]]
        results = evaluate_committee(directory, split, ev.episodes, seed, task_ids=ids)
        zero_shot[split] = {"summary": summarize(results), "tasks": [asdict(r) for r in results]}
    adapted: dict[str, list[dict[str, Any]]] = {}
    if spec.few_shot is not None:
        fs, manifest = spec.few_shot, load_manifest(directory)
        tasks = few_shot_tasks(spec, family)
        for steps in fs.finetune_steps:
            config = _sac_config(spec, seed, device, _finetune_starts(spec, steps))
            rows = few_shot(
                directory, "test", fs.shots, steps, fs.episodes, seed, config, task_ids=[t.task_id for t in tasks]
            )
            adapted[str(steps)] = [
                asdict(r) | {"covered": bool(manifest.select(t.params).covered)} for r, t in zip(rows, tasks)
            ]
    return {
        "k": k,
        "epsilon": epsilon,
        "method": method,
        "coverage": report.manifest.coverage,
        "steps_per_member": report.steps_per_member,
        "env_steps": report.steps_per_member * k,
        "cpu_seconds": report.cpu_seconds,
        "cpu_budget": None if budget is None else {"seconds": budget[0], "source": budget[1]},
        "machine": machine_record(report.threads) | {"matmul_dtype": report.matmul_dtype},
        "load_1min": load.summary(),
        "train_seconds_this_attempt": train_s,
        "curve": [[int(r["member_step"]) * k, float(r["episode_return"])] for r in read_training_log(directory)],
        "zero_shot": zero_shot,
        "few_shot": adapted,
    }


def _scratch(spec: ExperimentSpec, seed: int, directory: Path, device: str) -> dict[str, Any]:
    """SAC from scratch for each few-shot budget M on each few-shot task alone, scored like a fine-tuned member."""
    family = get_family(spec.family)
    assert spec.few_shot is not None
    fs = spec.few_shot
    scores: dict[str, list[dict[str, Any]]] = {}
    for steps in fs.finetune_steps:
        rows = []
        for task in few_shot_tasks(spec, family):
            sub = directory / f"{task.task_id}-{steps}"
            config = _sac_config(spec, seed, device, _finetune_starts(spec, steps))
            train_committee(spec.family, 1, 1.0, "gia", steps, sub, seed=seed, config=config, task_ids=[task.task_id],
                            progress=False)  # fmt: skip
            (result,) = evaluate_committee(sub, "test", fs.episodes, seed, task_ids=[task.task_id])
            rows.append({"task_id": task.task_id, "after": asdict(result.selected_score), "finetune_steps": steps})
        scores[str(steps)] = rows
    return {"few_shot": scores}
