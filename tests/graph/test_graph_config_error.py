"""A node that cannot start with its parameters exits with code 2; pacman-launch does not restart it."""

from __future__ import annotations

from pathlib import Path

from harness.graph import Graph, alive, write_params


def test_a_node_with_a_bad_checkpoint_stops_the_graph_without_restarts(committee: Path, tmp_path: Path) -> None:
    params = write_params(
        tmp_path / "graph.yaml",
        committee,
        policies={0: {"checkpoint": str(committee / "members" / "absent.safetensors")}},
    )
    graph = Graph(params)
    try:
        assert graph.process.wait(timeout=60) == 1, graph.output()
        out = graph.output()
        assert "[pacman_policy_0]" in out and "cannot start: parameter 'checkpoint'" in out
        assert "pacman_policy_0 exited with code 2 (configuration error): not restarting it" in out
        assert "restarting it in" not in out
        assert not any(alive(pid) for pid in graph.pids().values())
    finally:
        graph.kill()


def test_a_policy_that_cannot_configure_stops_the_graph_without_restarts(committee: Path, tmp_path: Path) -> None:
    policies = {
        1: {"autostart": False},
        2: {"autostart": False},
        0: {"autostart": False, "checkpoint": str(committee / "members" / "absent.safetensors")},
    }
    graph = Graph(write_params(tmp_path / "graph.yaml", committee, policies=policies))
    try:
        assert graph.process.wait(timeout=60) == 1, graph.output()
        out = graph.output()
        assert "[pacman_policy_0]" in out and "configure failed: parameter 'checkpoint'" in out
        assert "[launch] pacman_policy_0 failed to configure (its reason is in its log above)" in out
        assert "pacman_policy_0 exited with code 2 (configuration error): not restarting it" in out
        assert "restarting it in" not in out
        assert not any(alive(pid) for pid in graph.pids().values())
    finally:
        graph.kill()
