"""The real-time graph: fixed rate, zero-order hold, the watchdog, faults and node restarts."""

from __future__ import annotations

import math
import os
import signal
from collections.abc import Iterator
from pathlib import Path

import pytest

from pacman_msgs.msg import Action
from pacman_ros.nodes.wire import stamp_now
from tests.graph.graph_support import Graph, Probe, alive, wait_until, write_params

RATE_HZ = 100.0


@pytest.fixture(scope="module")
def graph(gappy_committee: Path, tmp_path_factory: pytest.TempPathFactory, probe: Probe) -> Iterator[Graph]:
    params = write_params(tmp_path_factory.mktemp("realtime") / "graph.yaml", gappy_committee, task_id="vel_1.500",
                          sim={"mode": "realtime", "rate_hz": RATE_HZ, "watchdog_timeout": 0.1})
    g = Graph(params, "--stable", "2")
    try:
        wait_until(lambda: any(a.member == 1 for a in probe.actions[-20:]), 60, f"actions of member 1\n{g.output()}")
        yield g
    finally:
        g.kill()


def test_realtime_sim_steps_at_its_rate(graph: Graph, probe: Probe) -> None:
    mark = len(probe.statuses)
    status = wait_until(lambda: probe.status("pacman_sim", after=mark), 5, "a sim status")
    assert status["mode"] == "realtime"
    assert abs(float(status["steps_per_s"]) - RATE_HZ) < 0.1 * RATE_HZ, status


def test_task_outside_every_ball_is_served_by_the_nearest_member_with_a_warning(graph: Graph, probe: Probe) -> None:
    marks = len(probe.statuses)
    probe.publish_task(parameters=[2.9])
    selection = wait_until(lambda: next((s for s in probe.selections if s.task_id == "vel_2.900"), None), 20,
                           "the selection of vel_2.900")
    assert selection.member == 2 and not selection.covered and math.isclose(selection.distance, 0.4)
    warning = wait_until(lambda: probe.events("pacman_selector: selection", after=marks), 10, "the warning")
    assert warning[-1].level == b"\x01" and "not covered" in warning[-1].message
    mark = len(probe.actions)
    wait_until(lambda: sum(a.member == 2 for a in probe.actions[mark:]) > 5, 10, "actions of member 2")
    probe.publish_task(parameters=[1.5])
    wait_until(lambda: probe.selections[-1].member == 1, 20, "member 1 selected again")


def test_nan_action_ends_the_episode_not_the_sim(graph: Graph, probe: Probe) -> None:
    episodes, lines = len(probe.episodes), len(graph.lines)
    latest = probe.observations[-1]
    # A command "newer" than any the member sends in this episode, so the sim holds it at the next tick.
    bad = Action(episode=latest.episode, step=latest.step + 10_000, member=probe.selections[-1].member,
                 action=[math.nan] * 6)
    stamp_now(bad.header.stamp)
    probe.action_pub.publish(bad)
    graph.wait_line(r"\[pacman_sim\] .*non-finite action from member 1", 10, after=lines)
    result = wait_until(lambda: next((r for r in probe.episodes[episodes:] if r.length < 200), None), 10,
                        "the cut episode's result")
    assert result.member == 1
    mark = len(probe.observations)
    wait_until(lambda: len(probe.observations) - mark > 20, 5, "the sim to keep stepping")


def test_killed_policy_watchdog_applies_safe_action_then_launcher_restarts_it(graph: Graph, probe: Probe) -> None:
    wait_until(lambda: probe.selections[-1].member == 1, 10, "member 1 selected")
    statuses, lines = len(probe.statuses), len(graph.lines)
    pid = graph.pids()["pacman_policy_1"]
    os.kill(pid, signal.SIGKILL)
    fired = wait_until(lambda: [s for s in probe.events("pacman_sim: watchdog", after=statuses) if s.level == b"\x01"],
                       10, "the watchdog warning")
    assert "applying the safe action (zeros)" in fired[0].message
    graph.wait_line(r"\[launch\] pacman_policy_1 exited with code -9: restarting it", 10, after=lines)
    restarted = graph.wait_line(r"\[launch\] started pacman_policy_1 \(pid (\d+)\)", 10, after=lines)
    assert int(restarted.group(1)) != pid
    back = wait_until(lambda: [s for s in probe.events("pacman_sim: watchdog", after=statuses) if s.level == b"\x00"],
                      60, "actions to come back")
    assert "actions from member 1 are back" in back[0].message
    mark = len(probe.statuses)
    status = wait_until(lambda: probe.status("pacman_sim", after=mark), 5, "a sim status")
    assert int(status["safe_action_steps"]) > 0 and status["watchdog_active"] == "False"


def test_launcher_stops_every_node_on_sigterm(graph: Graph) -> None:
    pids = graph.pids()
    graph.process.send_signal(signal.SIGTERM)
    assert graph.process.wait(timeout=30) == 0, graph.output()[-3000:]
    assert not any(alive(pid) for pid in pids.values())
