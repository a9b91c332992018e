"""The shipped forward/backward committee runs as is (`pacman-launch params/halfcheetah_fwdback.yaml`), and
the member the selector gives a target runs the way the target says: backward for the start-up target, then
forward once a forward target is published. Real DDS, real MuJoCo, the shipped checkpoints."""

from __future__ import annotations

import numpy as np

from harness.graph import REPO, Probe, serving_graph, wait_until
from pacman_ros.committee.manifest import load_manifest

SHIPPED = REPO / "committees" / "halfcheetah_fwdback"
X_VELOCITY = 8  # HalfCheetah's observation: 8 joint positions (x left out), then the velocities, x first


def _episode_velocity(probe: Probe, episode: int) -> float:
    """Mean forward velocity over steps 50-199 of one episode (after the start from rest)."""
    rows = wait_until(
        lambda: (
            (r := [o for o in list(probe.observations) if o.episode == episode and o.step >= 50])
            and r[-1].step >= 199
            and r
        ),
        60,
        f"episode {episode} to run to its end",
    )
    return float(np.mean([o.observation[X_VELOCITY] for o in rows]))


def _run_by(probe: Probe, member: int) -> int:
    """An episode ``member`` ran from its first step: the one after the first the sim ended on its actions.
    (An episode begun when the probe saw a selection may still start under the old member: the sim's copy
    of the selection can come later.)"""
    ended = wait_until(
        lambda: next((r for r in list(probe.episodes) if r.member == member), None), 60, f"an episode of {member}"
    )
    return ended.episode + 1


def test_the_shipped_committee_runs_each_target_the_way_it_points() -> None:
    manifest = load_manifest(SHIPPED)
    backward = manifest.select(np.array([-2.254])).member  # the start-up task of the params file
    probe = Probe()
    try:
        with serving_graph(REPO / "params" / "halfcheetah_fwdback.yaml", probe, member=backward) as graph:
            back = wait_until(
                lambda: next((s for s in probe.selections if s.task_id == "vel_-2.254"), None), 30, "the start-up task"
            )
            assert _episode_velocity(probe, _run_by(probe, backward)) < -1.0

            probe.publish_task(parameters=[2.0])
            forward = wait_until(
                lambda: next((s for s in probe.selections if s.sequence > back.sequence), None), 30, "the target"
            )
            assert forward.member == manifest.select(np.array([2.0])).member != backward
            assert _episode_velocity(probe, _run_by(probe, forward.member)) > 1.0
            probe.close()  # before the graph stops (Probe.close)
            assert graph.stop() == 0, graph.output()[-3000:]
    finally:
        probe.close()
