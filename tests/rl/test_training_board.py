"""TensorBoard event files per member beside the CSV log (issue 30 item 7), read back with TensorBoard's own
reader after a tiny real SAC run."""

from __future__ import annotations

from pathlib import Path

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from pacman_ros.rl.sac import SACConfig
from pacman_ros.rl.trainer import train_committee
from pacman_ros.rl.training_board import BOARD_EVERY, SCALARS, board_dir
from pacman_ros.rl.training_log import read_training_log


def test_each_member_logs_its_losses_and_returns_for_tensorboard(tmp_path: Path) -> None:
    cfg = SACConfig(hidden=(16, 16), batch_size=16, learning_starts=50, threads=1)
    train_committee("halfcheetah_vel", 2, 0.8, "gia", BOARD_EVERY, tmp_path, config=cfg, progress=False,
                    task_ids=["vel_0.500", "vel_2.500"])  # fmt: skip
    logged = read_training_log(tmp_path)
    for member in (0, 1):
        events = EventAccumulator(str(board_dir(tmp_path, member)))
        events.Reload()
        tags = set(events.Tags()["scalars"])
        assert tags == {*SCALARS.values(), "train/episode_return"}
        for tag in SCALARS.values():
            (point,) = events.Scalars(tag)  # one write, at member step BOARD_EVERY
            assert point.step == BOARD_EVERY
        returns = [e.value for e in events.Scalars("train/episode_return")]
        in_log = [float(r["episode_return"]) for r in logged if int(r["member"]) == member]
        assert len(returns) == len(in_log) and max(abs(a - b) for a, b in zip(returns, in_log)) < 1e-3
        assert events.Scalars("alpha")[0].value > 0
