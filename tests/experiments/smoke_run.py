"""The smoke experiment (experiments/smoke.yaml) as the experiment tests run it: its command on a local Ray
with 2 CPUs, the environment that finds this checkout, and whether a trial has saved part-way."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from pacman_ros.committee.directory import RESUME_NAME
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.rl.resume import read_resume

REPO = Path(__file__).resolve().parents[2]
SMOKE = REPO / "experiments" / "smoke.yaml"
VICTIM = "pacman-seed0"  # the trial whose worker the test kills


def experiment_command(out: Path) -> list[str]:
    return [sys.executable, "-m", "pacman_ros.tools.experiment", str(SMOKE), "--out", str(out), "--num-cpus", "2",
            "--json"]  # fmt: skip


def experiment_env() -> dict[str, str]:
    return os.environ | {"PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}


def saved_mid_run(trial: Path, final: int) -> bool:
    """The trial has completed a save (resume state, checkpoints, manifest) before the end of its training."""
    try:
        steps = min(read_resume(trial / RESUME_NAME)[0]["steps"])
        manifest = load_manifest(trial)
    except Exception:  # not written yet, or being written
        return False
    return 0 < steps < final and all(m.checkpoint for m in manifest.members)
