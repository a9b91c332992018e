"""Learning curves of a trained committee, drawn from its training log (one PNG per member)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pacman_ros.committee.directory import member_curve_path
from pacman_ros.rl.training_log import read_training_log


def plot_learning_curves(directory: str | Path, k: int) -> list[Path]:
    """One PNG per member: episode returns against the member's env steps, with a moving average."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_training_log(directory)
    written = []
    for j in range(k):
        mine = [r for r in rows if int(r["member"]) == j]
        x = np.array([int(r["member_step"]) for r in mine])
        y = np.array([float(r["episode_return"]) for r in mine])
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.plot(x, y, ".", alpha=0.35, label="episode return")
        w = min(10, len(y))
        if w > 1:
            ax.plot(x[w - 1 :], np.convolve(y, np.ones(w) / w, mode="valid"), "-", label=f"mean of {w}")
        ax.set_xlabel("member env steps")
        ax.set_ylabel("return")
        ax.set_title(f"member {j}")
        ax.legend(loc="lower right")
        fig.tight_layout()
        path = member_curve_path(directory, j)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=80)
        plt.close(fig)
        written.append(path)
    return written
