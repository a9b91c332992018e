"""The training log reads, and its learning curves draw, without torch (a reader of a committee needs no learner)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from pacman_ros.committee.directory import LOG_NAME, member_curve_path
from pacman_ros.rl.training_log import LOG_FIELDS


def test_curves_draw_from_the_log_without_loading_torch(tmp_path: Path) -> None:
    rows = [",".join(LOG_FIELDS)] + [
        f"{m},task_{m},{-10.0 + i:.4f},200,{200 * (i + 1)},0,{i:.2f}" for m in (0, 1) for i in range(12)
    ]
    (tmp_path / LOG_NAME).write_text("\n".join(rows) + "\n")
    code = (
        "import sys; from pacman_ros.rl.curves import plot_learning_curves; "
        f"plot_learning_curves({str(tmp_path)!r}, 2); "
        "sys.exit(3 if 'torch' in sys.modules else 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr or "pacman_ros.rl.curves loaded torch"
    assert all(member_curve_path(tmp_path, j).stat().st_size > 0 for j in (0, 1))
