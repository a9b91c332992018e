"""Load: 1,000 task descriptors per second for 10 s into a real-time graph while it controls.

The flood comes from its own process (tests/support/flood.py): valid targets that member 1 serves, with
every fifth descriptor malformed. What must hold: no node dies or restarts, the sim keeps its control rate
within 20%, member 1 keeps acting (few safe-action ticks), every node's memory stays bounded, the selector's
log stays readable (past 20 events a second they are counted, not logged), and after the flood the selection
is the last descriptor sent.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.graph.graph_support import (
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
        sim={"mode": "realtime", "rate_hz": RATE_HZ, "watchdog_timeout": 0.5},
    )
    with serving_graph(params, probe) as g:
        probe.wait_all_reporting(what=f"\n{g.output()}")
        yield g


def test_a_descriptor_flood_leaves_control_rate_memory_and_selection_intact(graph: Graph, probe: Probe) -> None:
    pids = graph.pids()
    before_rate = probe.sim_rate(2.0)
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
        during_rate = probe.sim_rate(FLOOD_S - 3.0)
        out, err = flood.communicate(timeout=60)
    finally:
        flood.kill()
    assert flood.returncode == 0, err
    sent = json.loads(out.splitlines()[-1])
    assert sent["rate"] > 0.9 * FLOOD_RATE, sent  # the flood really was 1,000 per second

    selection = wait_until(
        lambda: probe.selections[-1].task_id == "vel_1.600" and probe.selections[-1],
        20,
        "the last descriptor's selection",
    )
    assert selection.member == 1 and selection.covered
    after_rate = probe.sim_rate(2.0)
    after_rss = {name: rss_mb(pids[name]) for name in GRAPH_NODES}
    sim_after = probe.status("pacman_sim")
    selector_after = probe.status("pacman_selector")
    report = (
        f"rate {before_rate:.1f} -> {during_rate:.1f} (flood) -> {after_rate:.1f} steps/s; "
        f"rss MB {before_rss} -> {after_rss}; sim {sim_before} -> {sim_after}; "
        f"selector {selector_before} -> {selector_after}"
    )
    print(report)

    assert graph.pids() == pids and all(alive(pid) for pid in pids.values()), graph.output()[-3000:]
    assert "restarting" not in graph.output(), graph.output()[-3000:]
    for rate in (during_rate, after_rate):
        assert abs(rate - RATE_HZ) <= 0.2 * RATE_HZ, report
    ticks = during_rate * (FLOOD_S - 3.0)
    safe = int(sim_after["safe_action_steps"]) - int(sim_before["safe_action_steps"])
    assert safe < 0.1 * ticks, report  # the member kept acting through the flood
    assert int(sim_after["faults"]) == int(sim_before["faults"]), report
    refused = int(selector_after["refused"]) - int(selector_before["refused"])
    assert refused > 0, report  # malformed ones reached the selector and were refused (not all coalesced away)
    assert selector_after["task_id"] == "vel_1.600", report
    selector_lines = sum(line.startswith("[pacman_selector]") for line in graph.lines[lines:])
    assert selector_lines < 30 * (FLOOD_S + 5), f"{selector_lines} selector log lines: the flood flooded the log"
    assert int(selector_after["unreported_events"]) > 0, report  # counted, not logged one by one
    for name in GRAPH_NODES:
        assert after_rss[name] - before_rss[name] < RSS_SLACK_MB, report
