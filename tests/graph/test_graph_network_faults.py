"""A 2-second partition between the robot and compute hosts of a real-time graph (every packet over their
link dropped): once packets pass again, fresh actions return, no node restarted, and the selection is the
one from before. How soon they return is a figure (bench/bench_network.py measures it, and the case of a link
set down and up again, which heals only when the kernel brings the carrier back)."""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.graph import write_params
from harness.hosts import missing_tools
from harness.network_faults import FaultCase, run_case, split_graph

pytestmark = pytest.mark.skipif(bool(missing_tools()), reason=missing_tools() or "tools present")
REALTIME = {"mode": "realtime", "rate_hz": 50.0, "watchdog_timeout": 0.1, "allow_rate_mismatch": True}


def test_the_graph_recovers_from_a_two_second_partition(tmp_path: Path, committee: Path) -> None:
    params = write_params(tmp_path / "graph.yaml", committee, task_id="vel_1.500", sim=REALTIME)
    with split_graph(params) as (robot, compute, graphs):
        graphs[1].wait_line(r"selected \(sequence", 60)  # member 1 acts
        result = run_case(FaultCase("partition 2 s", 2.0, partition="drop"), robot, compute, graphs)
    print(result)
    assert result.heal_to_fresh_s is not None, result  # fresh actions came back after the partition
    assert result.restarts == 0 and result.selection_kept, result
    assert result.safe_ticks > 0, "the watchdog covered the partition with the safe action"
