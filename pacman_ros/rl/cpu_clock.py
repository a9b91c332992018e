"""Training time as CPU seconds of the training process, carried across resumes: what a compute budget counts.

Wall-clock time on a shared machine measures the load beside a run as much as the run, so an "equal time"
comparison needs the CPU time the training process itself used (time.process_time: every thread of the
process, user and system). With the torch threads fixed that is a budget two arms can be given alike.

The count lives in <committee>/training_cpu.json, written at each save beside the resume state, so a resumed
run goes on counting from the saved point. CPU time spent after the last save is lost with a killed process,
as the steps it bought are: both are taken again.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from pacman_ros.committee.directory import atomic_write

CPU_NAME = "training_cpu.json"  # {"cpu_seconds": float, "steps": int}: the training's CPU seconds at the last save


class CpuClock:
    """The CPU seconds a committee's training has used: those of earlier runs (at the saved point) plus this
    process's since the clock started."""

    def __init__(self, directory: Path, resumed: bool) -> None:
        self._path = directory / CPU_NAME
        self.carried = read_cpu_seconds(directory) if resumed else 0.0
        self._start = time.process_time()

    def used(self) -> float:
        return self.carried + time.process_time() - self._start

    def save(self, steps: int) -> float:
        """Record the seconds used so far, at member step ``steps`` (the state just saved); returns them."""
        doc = {"cpu_seconds": round(self.used(), 3), "steps": int(steps)}
        atomic_write(self._path, json.dumps(doc).encode())
        return doc["cpu_seconds"]


def read_cpu_seconds(directory: Path) -> float:
    """The training CPU seconds recorded in ``directory`` at its last save (0 for none recorded)."""
    path = Path(directory) / CPU_NAME
    if not path.exists():
        return 0.0
    return float(json.loads(path.read_text())["cpu_seconds"])
