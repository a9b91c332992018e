"""Learning curves of a trained committee, drawn from its training log (one PNG per member).

Drawn on matplotlib's Agg canvas directly (never pyplot's global state), with fixed margins: every training
run ends here, and a tight layout cost more than the tiny runs of the tests themselves.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pacman_ros.committee.directory import member_curve_path
from pacman_ros.rl.training_log import read_training_log

MOVING_MEAN = 10  # episodes in the moving average drawn over the returns


def plot_learning_curves(directory: str | Path, k: int) -> list[Path]:
    """One PNG per member: episode returns against the member's env steps, with a moving average."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = read_training_log(directory)
    written = []
    for j in range(k):
        mine = [r for r in rows if int(r["member"]) == j]
        x = np.array([int(r["member_step"]) for r in mine])
        y = np.array([float(r["episode_return"]) for r in mine])
        fig = Figure(figsize=(6, 3.5), dpi=80)
        canvas = FigureCanvasAgg(fig)
        fig.subplots_adjust(left=0.12, right=0.97, bottom=0.15, top=0.9)
        ax = fig.add_subplot()
        ax.plot(x, y, ".", alpha=0.35, label="episode return")
        w = min(MOVING_MEAN, len(y))
        if w > 1:
            ax.plot(x[w - 1 :], np.convolve(y, np.ones(w) / w, mode="valid"), "-", label=f"mean of {w}")
        ax.set_xlabel("member env steps")
        ax.set_ylabel("return")
        ax.set_title(f"member {j}")
        ax.legend(loc="lower right")
        path = member_curve_path(directory, j)
        path.parent.mkdir(parents=True, exist_ok=True)
        canvas.print_png(str(path))
        written.append(path)
    return written
