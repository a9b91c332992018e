"""A picture of a cover: tasks, representatives and epsilon-balls, for checking a committee by eye.

1-D and 2-D parameters are drawn as they are (balls are intervals, squares under L-inf or circles
under L2); higher dimensions are projected on their first two principal components, where balls
have no faithful shape; tasks are coloured by the first member covering them. Uses matplotlib's Agg canvas
directly, so it never touches pyplot's global backend.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from pacman_ros.committee.cover import Cover, as_points


def plot_cover(path: str | Path, params: np.ndarray, cover: Cover, title: str = "") -> Path:
    """Draw ``cover`` of ``params`` (n, d) into a PNG at ``path``; returns the path."""
    params = as_points(params, dim=cover.representatives.shape[1])
    fig = Figure(figsize=(7, 5 if params.shape[1] > 1 else 3), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    colours = [f"C{k % 10}" for k in range(cover.k)]
    uncovered = np.zeros(params.shape[0], dtype=bool)
    uncovered[cover.uncovered] = True
    d = params.shape[1]
    if d == 1:
        for k, c in enumerate(cover.representatives[:, 0]):
            ax.axvspan(
                c - cover.epsilon,
                c + cover.epsilon,
                ymin=0.1 + 0.8 * k / cover.k,
                ymax=0.1 + 0.8 * (k + 1) / cover.k,
                color=colours[k],
                alpha=0.25,
            )
            ax.plot([c], [0.1 + 0.8 * (k + 0.5) / cover.k], marker="*", ms=12, color=colours[k], label=f"member {k}")
        ax.plot(params[~uncovered, 0], np.full((~uncovered).sum(), 0.05), "k|", ms=14, label="task")
        ax.plot(params[uncovered, 0], np.full(uncovered.sum(), 0.05), "rx", ms=8, label="uncovered")
        ax.set_ylim(0, 1)
        ax.set_yticks([])
        ax.set_xlabel("task parameter")
    else:
        xy, reps = (params, cover.representatives) if d == 2 else _pca2(params, cover.representatives)
        owner = np.full(params.shape[0], -1)  # first member covering each task (clusters overlap)
        for k in reversed(range(cover.k)):
            owner[cover.memberships[k]] = k
        for k in range(cover.k):
            mine = owner == k
            ax.scatter(xy[mine, 0], xy[mine, 1], s=18, color=colours[k])
            ax.scatter(reps[k, 0], reps[k, 1], marker="*", s=200, color=colours[k], edgecolor="k", label=f"member {k}")
            if d == 2:
                e = cover.epsilon
                ball = (
                    Rectangle((reps[k, 0] - e, reps[k, 1] - e), 2 * e, 2 * e)
                    if cover.norm == "linf"
                    else Circle((reps[k, 0], reps[k, 1]), e)
                )
                ball.set(facecolor=colours[k], alpha=0.15, edgecolor=colours[k])
                ax.add_patch(ball)
        ax.scatter(xy[uncovered, 0], xy[uncovered, 1], marker="x", s=40, color="red", label="uncovered")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("theta[0]" if d == 2 else "PC 1")
        ax.set_ylabel("theta[1]" if d == 2 else "PC 2")
    ax.set_title(
        title or f"{cover.k} members, epsilon={cover.epsilon:g} ({cover.norm}), coverage {cover.coverage:.1%}",
        fontsize=9,
    )
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    return path


def _pca2(params: np.ndarray, reps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Project tasks and representatives on the tasks' first two principal components."""
    mean = params.mean(axis=0)
    _, _, vt = np.linalg.svd(params - mean, full_matrices=False)
    basis = vt[:2].T
    if basis.shape[1] < 2:  # a single task: nothing to spread along a second axis
        basis = np.pad(basis, ((0, 0), (0, 2 - basis.shape[1])))
    return (params - mean) @ basis, (reps - mean) @ basis
