"""The shipped forward/backward committee runs as is (`pacman-launch params/halfcheetah_fwdback.yaml`), and
the member the selector gives a target runs the way the target says: backward for the start-up target, then
forward once a forward target is published. Real DDS, real MuJoCo, the shipped checkpoints."""

from __future__ import annotations

import numpy as np

from pacman_ros.committee.manifest import load_manifest
from tests.graph.graph_support import REPO, Probe, serving_graph, wait_until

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


def test_the_shipped_committee_runs_each_target_the_way_it_points() -> None:
    manifest = load_manifest(SHIPPED)
    backward = manifest.select(np.array([-2.254])).member  # the start-up task of the params file
    probe = Probe()
    try:
        with serving_graph(REPO / "params" / "halfcheetah_fwdback.yaml", probe, member=backward) as graph:
            back = wait_until(
                lambda: next((s for s in probe.selections if s.task_id == "vel_-2.254"), None), 30, "the start-up task"
            )
            first = wait_until(lambda: next((o for o in probe.observations if o.step == 0), None), 60, "a reset")
            assert _episode_velocity(probe, first.episode) < -1.0

            probe.publish_task(parameters=[2.0])
            forward = wait_until(
                lambda: next((s for s in probe.selections if s.sequence > back.sequence), None), 30, "the target"
            )
            assert forward.member == manifest.select(np.array([2.0])).member != backward
            seen = len(probe.observations)  # the switch has been published: an episode begun after it runs forward
            started = wait_until(
                lambda: next((o for o in list(probe.observations)[seen:] if o.step == 0), None),
                60,
                "an episode begun after the switch",
            )
            assert _episode_velocity(probe, started.episode) > 1.0
            assert graph.stop() == 0, graph.output()[-3000:]
    finally:
        probe.close()
