"""pacman-demo end to end on a tiny committee with gaps: the script, the swap, the table and the plot."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pacman_ros.committee.manifest import load_manifest
from pacman_ros.tools import demo, demo_report, demo_tasks


def test_script_has_training_held_out_and_uncovered_targets(gappy_committee: Path) -> None:
    manifest = load_manifest(gappy_committee)
    tasks = demo_tasks.script(manifest)
    kinds = [t.kind for t in tasks]
    assert kinds.count("train") == manifest.k and kinds.count("test") == 2 and kinds[-1] == "out of cover"
    for task in tasks:
        assert manifest.select(np.array([task.target])).covered == (task.kind != "out of cover")


def test_demo_runs_the_graph_swaps_and_shuts_down_cleanly(gappy_committee: Path, tmp_path: Path) -> None:
    params = tmp_path / "demo.yaml"
    source = Path(__file__).parents[2] / "params" / "halfcheetah_vel.yaml"
    params.write_text(source.read_text().replace("../committees/halfcheetah_vel", str(gappy_committee)))
    assert demo.main(["--params", str(params), "--out", str(tmp_path / "out")]) == 0
    result = json.loads((tmp_path / "out" / "demo.json").read_text())
    assert result["launch_exit_code"] == 0 and result["swap"]["accepted"]
    assert all(t["length"] == 200 for t in result["tasks"])
    assert (tmp_path / "out" / "demo.png").stat().st_size > 10_000
    assert (tmp_path / "out" / "run.mcap").stat().st_size > 10_000  # the plot is drawn from this recording


def test_the_shipped_committee_tracks_every_covered_demo_target(tmp_path: Path) -> None:
    """Issue 7's bar on the real thing: `make demo`'s run, covered targets within 0.3 m/s over the second
    half of each episode (held-out ones near a ball's edge included), the swap answered inside the episode."""
    params = Path(__file__).parents[2] / "params" / "halfcheetah_vel.yaml"
    assert demo.main(["--params", str(params), "--out", str(tmp_path / "out")]) == 0
    result = json.loads((tmp_path / "out" / "demo.json").read_text())
    covered = [t for t in result["tasks"] if t["covered"]]
    assert len(covered) == 5 and {t["kind"] for t in covered} == {"train", "test"}
    assert all(t["tracking_error"] < 0.3 for t in covered), [(t["task_id"], t["tracking_error"]) for t in covered]
    assert result["swap"]["accepted"] and demo.SWAP_STEP <= result["swap"]["step"] < 200, result["swap"]


def test_the_plot_draws_an_episode_the_recorder_lost(tmp_path: Path) -> None:
    """On a loaded machine the recorder can fall behind and lose an episode's states: the plot still comes."""
    kept = demo_tasks.TaskRun(demo_tasks.ScriptedTask("vel_1.000", 1.0, "train"), member=0, covered=True, length=3)
    kept.velocities, kept.members = [0.5, 0.9, 1.0], [0, 0, 0]
    lost = demo_tasks.TaskRun(demo_tasks.ScriptedTask("vel_2.000", 2.0, "test"), member=1, covered=False, length=200)
    demo_report.plot([kept, lost], {"task": 1, "step": 100, "member": 1, "accepted": True}, tmp_path / "demo.png")
    assert (tmp_path / "demo.png").stat().st_size > 0 and np.isnan(lost.tracking_error)
