"""The real-time graph: fixed rate, zero-order hold, the watchdog, faults and node restarts."""

from __future__ import annotations

import math
import os
import re
import signal
from collections.abc import Iterator
from pathlib import Path

import pytest

from harness.graph import Graph, Probe, alive, serving_graph, wait_until, write_params
from pacman_msgs.msg import Action
from pacman_ros.nodes.wire import stamp_now
from tests.support.commands import pacman_ctl

RATE_HZ = 50.0
WATCHDOG_S = 0.5  # generous: on a loaded 2-core machine a live policy can stall for 100 ms


@pytest.fixture(scope="module")
def graph(gappy_committee: Path, tmp_path_factory: pytest.TempPathFactory, probe: Probe) -> Iterator[Graph]:
    params = write_params(
        tmp_path_factory.mktemp("realtime") / "graph.yaml",
        gappy_committee,
        task_id="vel_1.500",
        sim={"mode": "realtime", "rate_hz": RATE_HZ, "watchdog_timeout": WATCHDOG_S, "allow_rate_mismatch": True},
    )
    with serving_graph(params, probe, "--stable", "2") as g:
        yield g
        probe.close()  # before the graph stops (Probe.close)


def test_realtime_sim_steps_on_its_clock(graph: Graph, probe: Probe) -> None:
    probe.wait_all_reporting()
    assert probe.status("pacman_sim")["mode"] == "realtime"
    # The sim's own step counter moves on by a second's worth of ticks while member 1 acts. How closely simulated
    # time follows the wall clock depends on the machine's load, so it is no check here: tests/sim/test_realtime.py
    # checks that late ticks are made up, and bench/bench_graph.py --realtime measures the rate.
    start = int(probe.status("pacman_sim")["steps"])
    wait_until(lambda: int(probe.status("pacman_sim")["steps"]) >= start + RATE_HZ, 60, "a second of real-time ticks")


def test_task_outside_every_ball_is_served_by_the_nearest_member_with_a_warning(graph: Graph, probe: Probe) -> None:
    marks = len(probe.statuses)
    probe.publish_task(parameters=[2.9])
    selection = wait_until(
        lambda: next((s for s in probe.selections if s.task_id == "vel_2.900"), None), 20, "the selection of vel_2.900"
    )
    assert selection.member == 2 and not selection.covered and math.isclose(selection.distance, 0.4)
    warning = wait_until(lambda: probe.events("pacman_selector: selection", after=marks), 10, "the warning")
    assert warning[-1].level == b"\x01" and "not covered" in warning[-1].message
    mark = len(probe.actions)
    wait_until(lambda: sum(a.member == 2 for a in probe.actions[mark:]) > 5, 10, "actions of member 2")
    probe.publish_task(parameters=[1.5])
    wait_until(lambda: probe.selections[-1].member == 1, 20, "member 1 selected again")


def test_nan_action_ends_the_episode_not_the_sim(graph: Graph, probe: Probe) -> None:
    # The previous test's descriptors may still be switching members: start once member 1 is selected.
    wait_until(lambda: probe.selections and probe.selections[-1].member == 1, 10, "member 1 selected")
    mark = len(probe.actions)  # member 1 acting for a while: the episode's last valid action is its own
    wait_until(lambda: sum(a.member == 1 for a in probe.actions[mark:]) > 5, 10, "actions of member 1")
    episodes, lines = len(probe.episodes), len(graph.lines)
    fault = re.compile(r"\[pacman_sim\] .*non-finite action from member 1")

    def sent_nan() -> bool:
        """A command "newer" than any the member sends in the newest episode the probe recorded, so the sim holds
        it at its next tick; sent again while the sim has not said so (the recording lags under load, and an
        episode may end meanwhile: the sim ignores an action of an episode gone)."""
        if any(fault.search(line) for line in graph.lines[lines:]):
            return True
        latest = probe.observations[-1]
        bad = Action(episode=latest.episode, step=latest.step + 10_000, member=1, action=[math.nan] * 6)
        stamp_now(bad.header.stamp)
        probe.action_pub.publish(bad)
        return False

    wait_until(sent_nan, 30, "the sim's line on the non-finite action", poll_s=0.25)
    result = wait_until(
        lambda: next((r for r in probe.episodes[episodes:] if r.length < 200), None), 10, "the cut episode's result"
    )
    assert result.member == 1
    mark = len(probe.observations)
    wait_until(lambda: len(probe.observations) - mark > 20, 20, "the sim to keep stepping")


def test_killed_policy_watchdog_applies_safe_action_then_launcher_restarts_it(graph: Graph, probe: Probe) -> None:
    wait_until(lambda: probe.selections[-1].member == 1, 10, "member 1 selected")
    statuses, lines = len(probe.statuses), len(graph.lines)
    pid = graph.pids()["pacman_policy_1"]
    os.kill(pid, signal.SIGKILL)
    fired = wait_until(
        lambda: [s for s in probe.events("pacman_sim: watchdog", after=statuses) if s.level == b"\x01"],
        10,
        "the watchdog warning",
    )
    assert "applying the safe action (zeros)" in fired[0].message
    graph.wait_line(r"\[launch\] pacman_policy_1 exited with code -9: restarting it", 10, after=lines)
    restarted = graph.wait_line(r"\[launch\] started pacman_policy_1 \(pid (\d+)\)", 10, after=lines)
    assert int(restarted.group(1)) != pid
    back = wait_until(
        lambda: [s for s in probe.events("pacman_sim: watchdog", after=statuses) if s.level == b"\x00"],
        60,
        "actions to come back",
    )
    assert "actions from member 1 are back" in back[0].message
    mark = len(probe.statuses)
    status = wait_until(lambda: probe.status("pacman_sim", after=mark), 20, "a sim status")
    assert int(status["safe_action_steps"]) > 0 and status["watchdog_active"] == "False"


@pytest.mark.parametrize("label", ["my_fast_run", ""], ids=["user-label", "id"])  # the next test expects vel_2.600
def test_killed_selector_is_restarted_and_resumes_the_running_task(graph: Graph, probe: Probe, label: str) -> None:
    probe.withdraw_task()  # no live publisher holds a descriptor: the restarted selector must find the task itself
    task_id = label or "vel_2.600"  # a label names no task: the sim's status carries its parameters too
    done = pacman_ctl("task", "--params", "2.6", *(["--label", label] if label else []))
    assert done.returncode == 0 and "member 2" in done.stdout, done
    mark = len(probe.actions)
    wait_until(lambda: sum(a.member == 2 for a in probe.actions[mark:]) > 5, 10, "actions of member 2")
    selections, actions, lines = len(probe.selections), len(probe.actions), len(graph.lines)
    os.kill(graph.pids()["pacman_selector"], signal.SIGKILL)
    graph.wait_line(r"\[launch\] started pacman_selector", 10, after=lines)
    graph.wait_line(rf"\[pacman_selector\] .*resuming the task the sim is running, {task_id}", 30, after=lines)
    # Control went on while the selector was down: member 2 kept acting, and no other member took over. (Whether
    # the sim's watchdog fired is no check: on a loaded machine a live policy can miss its timeout.)
    while_down = probe.actions[actions:]
    assert while_down and {a.member for a in while_down} == {2}, "control stopped while the selector was down"
    resumed = wait_until(lambda: probe.selections[selections:], 10, "the resumed selection")[0]
    assert (resumed.task_id, resumed.member, resumed.sequence) == (task_id, 2, 1)
    assert list(resumed.parameters) == [2.6]


def test_restarted_sim_is_served_again_without_restarting_the_policies(graph: Graph, probe: Probe) -> None:
    lines, policies = len(graph.lines), {n: p for n, p in graph.pids().items() if n.startswith("pacman_policy")}
    old_episode = probe.observations[-1].episode
    assert old_episode >= 3, "the sim has run long enough to tell its episodes from a new sim's"
    os.kill(graph.pids()["pacman_sim"], signal.SIGKILL)
    graph.wait_line(r"\[launch\] started pacman_sim", 10, after=lines)
    graph.wait_line(r"\[pacman_sim\] .*selection \d+: member None -> 2, task vel_2.600", 30, after=lines)
    mark = len(probe.actions)
    wait_until(
        lambda: any(a.member == 2 and a.episode <= 1 for a in probe.actions[mark:]),
        20,
        "member 2 acting in the new sim's episodes (counted from 0 again)",
    )
    assert {n: p for n, p in graph.pids().items() if n.startswith("pacman_policy")} == policies


def test_launcher_stops_every_node_on_sigterm(graph: Graph) -> None:
    pids = graph.pids()
    graph.process.send_signal(signal.SIGTERM)
    assert graph.process.wait(timeout=30) == 0, graph.output()[-3000:]
    assert not any(alive(pid) for pid in pids.values())
