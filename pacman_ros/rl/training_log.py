"""training_log.csv, a committee's episode log: written during training, read by the curves and the reports.

Apart from the training loop so that reading a log needs neither torch nor a simulator.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

from pacman_ros.committee.directory import LOG_NAME

if TYPE_CHECKING:
    from pacman_ros.rl.rollout import EpisodeRecord
    from pacman_ros.tasks.family import Task

LOG_FIELDS = ("member", "task_id", "episode_return", "length", "member_step", "success", "wall_s")


class EpisodeLog:
    """training_log.csv: one row per finished episode; a resumed run appends to the log it continues.

    keep_bytes: an exact resume cuts the log back to its length at the saved state first, so episodes
    logged after that state (and lost with a killed process) are not logged twice.
    """

    def __init__(self, directory: Path, tasks: list[Task], resume: bool, keep_bytes: int | None = None) -> None:
        path = directory / LOG_NAME
        append = resume and path.exists()
        if append and keep_bytes is not None:
            with open(path, "r+b") as f:
                f.truncate(keep_bytes)
        self._tasks = tasks
        self._file = open(path, "a" if append else "w", newline="")  # noqa: SIM115 (closed in close())
        self._writer = csv.writer(self._file)
        if not append:
            self._writer.writerow(LOG_FIELDS)
        self._start = time.perf_counter()

    def write(self, r: EpisodeRecord) -> None:
        self._writer.writerow(
            (
                r.member,
                self._tasks[r.task].task_id,
                f"{r.ret:.4f}",
                r.length,
                r.member_step,
                int(r.success),
                f"{time.perf_counter() - self._start:.2f}",
            )
        )

    def flush(self) -> int:
        """Push the rows to the file; returns its length in bytes."""
        self._file.flush()
        return self._file.tell()

    def __enter__(self) -> EpisodeLog:
        return self

    def __exit__(self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None) -> None:
        self._file.close()


def read_training_log(directory: str | Path) -> list[dict[str, str]]:
    """The rows of a committee's training_log.csv."""
    with open(Path(directory) / LOG_NAME, newline="") as f:
        return list(csv.DictReader(f))
