"""TensorBoard event files per member, beside the CSV log: training you can watch while it runs.

    <committee>/tensorboard/member_<k>/events.out.tfevents.*

    tensorboard --logdir <committee>/tensorboard        (docs/training.md)

Per member, at its env step: train/episode_return at every finished episode, and every BOARD_EVERY steps the
last update's loss/critic, loss/actor, q/mean, alpha and entropy. The values are read off the learner only
then (one device sync each time), so watching costs the loop almost nothing. A resumed run opens new event
files with purge_step at its resume point: TensorBoard drops what an earlier, killed run logged past it.
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import Any

from pacman_ros.rl.rollout import EpisodeRecord
from pacman_ros.rl.sac import EnsembleSAC

BOARD_DIR = "tensorboard"  # inside the committee directory
BOARD_EVERY = 1000  # member steps between two writes of the losses
SCALARS = {  # member_metrics() name -> TensorBoard tag
    "critic_loss": "loss/critic",
    "actor_loss": "loss/actor",
    "q_mean": "q/mean",
    "alpha": "alpha",
    "entropy": "entropy",
}


def board_dir(directory: str | Path, member: int) -> Path:
    """The event-file directory of one member."""
    return Path(directory) / BOARD_DIR / f"member_{member}"


class TrainingBoard:
    """One TensorBoard writer per member."""

    def __init__(self, directory: Path, k: int, start_step: int) -> None:
        from torch.utils.tensorboard import SummaryWriter

        purge = start_step if start_step > 0 else None
        self._writers: list[Any] = [SummaryWriter(str(board_dir(directory, j)), purge_step=purge) for j in range(k)]

    def episode(self, record: EpisodeRecord) -> None:
        self._writers[record.member].add_scalar("train/episode_return", record.ret, record.member_step)

    def losses(self, learner: EnsembleSAC, step: int) -> None:
        """The last update's figures of every member at member step ``step`` (nothing before the first update)."""
        for name, values in learner.member_metrics().items():
            for writer, value in zip(self._writers, values):
                writer.add_scalar(SCALARS[name], float(value), step)

    def flush(self) -> None:
        for writer in self._writers:
            writer.flush()

    def __enter__(self) -> TrainingBoard:
        return self

    def __exit__(self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None) -> None:
        for writer in self._writers:
            writer.close()
