"""pacman-demo's report: the table per task, the plot of target and actual velocity, and demo.json."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from pacman_ros.tools.demo_tasks import TaskRun

CONTROL_DT = 0.05  # HalfCheetah's control step, in simulated seconds


def table(runs: list[TaskRun]) -> str:
    header = (
        f"{'task':<11} {'kind':<13} {'member':>6} {'covered':>7} {'dist':>6} {'|v-target|':>10} "
        f"{'return':>9} {'oracle':>6} {'oracle return':>13}"
    )
    lines = [header, "-" * len(header)]
    for r in runs:
        lines.append(
            f"{r.task.task_id:<11} {r.task.kind:<13} {r.member:>6} {'yes' if r.covered else 'NO':>7} "
            f"{r.distance:>6.3f} {r.tracking_error:>10.3f} {r.episode_return:>9.1f} "
            f"{r.oracle_member:>6} {r.oracle_return:>13.1f}"
        )
    return "\n".join(lines)


def plot(runs: list[TaskRun], swap: dict, path: Path) -> None:
    """Target and actual velocity over simulated time, coloured by the acting member."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = plt.get_cmap("tab10")
    fig, ax = plt.subplots(figsize=(12, 4.5))
    start, seen = 0, set()
    swap_time = None
    for index, run in enumerate(runs):
        t = (start + np.arange(max(len(run.velocities), 1))) * CONTROL_DT  # one point of time for a lost episode
        v = np.asarray(run.velocities)
        for member in sorted(set(run.members)):
            mask = np.asarray(run.members) == member
            label = f"member {member}" if member not in seen else None
            seen.add(member)
            ax.plot(t[mask], v[mask], ".", ms=2.5, color=colours(member), label=label)
        ax.plot([t[0], t[-1]], [run.task.target] * 2, "k--", lw=1.2, label="target" if index == 0 else None)
        ax.text(t[len(t) // 2], -0.55, f"{run.task.task_id}\n{run.task.kind}", ha="center", va="top", fontsize=7)
        if not run.covered:
            ax.axvspan(t[0], t[-1], color="red", alpha=0.08, label="out of cover")
        if index == swap["task"] and swap["member"] >= 0:
            swap_time = (start + swap["step"]) * CONTROL_DT
        start += len(t) + 10
    if swap_time is not None:
        ax.axvline(
            swap_time,
            color="purple",
            lw=1.5,
            label=f"checkpoint swap (member {swap['member']}, {'accepted' if swap['accepted'] else 'refused'})",
        )
    ax.set_xlabel("simulated time (s); one lock-step episode per task")
    ax.set_ylabel("forward velocity (m/s)")
    ax.set_ylim(-1.3, 3.8)
    ax.set_title("pacman-demo: HalfCheetahVel committee on the ROS 2 graph")
    ax.legend(loc="upper left", fontsize=8, ncols=3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_json(path: Path, runs: list[TaskRun], swap: dict, launch_exit_code: int, recording: Path) -> None:
    """demo.json: every task's row, the swap, the launcher's exit code and the recording's path."""
    path.write_text(
        json.dumps(
            {
                "tasks": [
                    {
                        **asdict(r.task),
                        "member": r.member,
                        "covered": r.covered,
                        "distance": r.distance,
                        "tracking_error": r.tracking_error,
                        "return": r.episode_return,
                        "length": r.length,
                        "oracle_member": r.oracle_member,
                        "oracle_return": r.oracle_return,
                    }
                    for r in runs
                ],
                "swap": swap,
                "launch_exit_code": launch_exit_code,
                "recording": str(recording),
            },
            indent=2,
        )
    )
