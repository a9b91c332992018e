"""Load: 1,000 task descriptors per second for 10 s into a real-time graph while it controls.

The flood comes from its own process (tests/support/flood.py): valid targets that member 1 serves, with
every fifth descriptor malformed. What must hold: no node dies or restarts, the sim keeps stepping and member 1
keeps acting through the flood, every node's memory stays bounded, the selector's log stays readable (past 20
events a second they are counted, not logged), and after the flood the selection is the last descriptor sent.
How close the control rate stays to 50 Hz, and what share of ticks the safe action fills, are figures of the
machine's load: the test prints them and asserts none.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from harness.graph import (
    GRAPH_NODES,
    REPO,
    Graph,
    Probe,
    alive,
    rss_mb,
    serving_graph,
    wait_until,
    write_params,
)

RATE_HZ = 50.0
FLOOD_RATE, FLOOD_S = 1000, 10
RSS_SLACK_MB = 25.0  # growth allowed per node: allocator and DDS history warm-up, not a leak of 10,000 messages


@pytest.fixture(scope="module")
def graph(committee: Path, tmp_path_factory: pytest.TempPathFactory, probe: Probe) -> Iterator[Graph]:
    params = write_params(
        tmp_path_factory.mktemp("load") / "graph.yaml",
        committee,
        task_id="vel_1.500",
        sim={"mode": "realtime", "rate_hz": RATE_HZ, "watchdog_timeout": 0.5, "allow_rate_mismatch": True},
    )
    with serving_graph(params, probe) as g:
        probe.wait_all_reporting(what=f"\n{g.output()}")
        yield g
        probe.close()  # before the graph stops (Probe.close)


def test_a_descriptor_flood_leaves_control_memory_and_selection_intact(graph: Graph, probe: Probe) -> None:
    pids = graph.pids()
    before_rss = {name: rss_mb(pids[name]) for name in GRAPH_NODES}
    lines = len(graph.lines)
    sim_before = probe.status("pacman_sim")
    selector_before = probe.status("pacman_selector")

    flood = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tests.support.flood",
            "--rate",
            str(FLOOD_RATE),
            "--seconds",
            str(FLOOD_S),
            "--targets",
            "1.2",
            "1.5",
            "1.8",
            "--final",
            "1.6",
        ],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_until(
            lambda: probe.selections and probe.selections[-1].task_id in ("vel_1.200", "vel_1.800"),
            30,
            "the flood to reach the selector",
        )
        acted = len(probe.actions)
        during_rate = probe.sim_rate(FLOOD_S - 3.0)
        acting = sum(a.member == 1 for a in probe.actions[acted:])
        out, err = flood.communicate(timeout=60)
    finally:
        flood.kill()
    assert flood.returncode == 0, err
    sent = json.loads(out.splitlines()[-1])

    selection = wait_until(
        lambda: probe.selections[-1].task_id == "vel_1.600" and probe.selections[-1],
        20,
        "the last descriptor's selection",
    )
    assert selection.member == 1 and selection.covered
    after_rss = {name: rss_mb(pids[name]) for name in GRAPH_NODES}
    # Statuses are periodic: wait for the first of each node that reports the last descriptor's task.
    sim_after, selector_after = (
        wait_until(
            lambda: (status := probe.status(name)) and status["task_id"] == "vel_1.600" and status,
            20,
            f"a status of {name} on vel_1.600",
        )
        for name in ("pacman_sim", "pacman_selector")
    )
    report = (
        f"flood {sent}; rate {during_rate:.1f} steps/s during it, member 1 acted {acting} times; "
        f"rss MB {before_rss} -> {after_rss}; sim {sim_before} -> {sim_after}; "
        f"selector {selector_before} -> {selector_after}"
    )
    print(report)

    assert graph.pids() == pids and all(alive(pid) for pid in pids.values()), graph.output()[-3000:]
    assert "restarting" not in graph.output(), graph.output()[-3000:]
    assert int(sim_after["steps"]) > int(sim_before["steps"]) and acting > 0, report  # stepping, member 1 acting
    assert int(sim_after["faults"]) == int(sim_before["faults"]), report
    refused = int(selector_after["refused"]) - int(selector_before["refused"])
    assert refused > 0, report  # malformed ones reached the selector and were refused (not all coalesced away)
    assert selector_after["task_id"] == "vel_1.600", report
    selector_lines = sum(line.startswith("[pacman_selector]") for line in graph.lines[lines:])
    assert selector_lines < 30 * (FLOOD_S + 5), f"{selector_lines} selector log lines: the flood flooded the log"
    assert int(selector_after["unreported_events"]) > 0, report  # counted, not logged one by one
    for name in GRAPH_NODES:
        assert after_rss[name] - before_rss[name] < RSS_SLACK_MB, report
