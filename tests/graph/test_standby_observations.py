"""``observe_standing_by: false`` on the launched graph, over DDS: a policy process none of whose members acts has
no reader on /sim/observation (DDS delivers it nothing), the selected member's process has one, and a task switch
moves the reader to the new member, which then acts: in lock-step the sim sends an unanswered observation again,
so one that went out before the new reader matched is not lost. By default every policy process keeps its reader
(tests/graph/test_graph_lockstep.py)."""

from __future__ import annotations

from pathlib import Path

from harness.graph import Probe, serving_graph, wait_until, write_params


def test_only_the_acting_member_reads_observations_and_a_switch_moves_the_reader(
    committee: Path, tmp_path: Path, probe: Probe
) -> None:
    dropping = {"observe_standing_by": False}
    params = write_params(tmp_path / "graph.yaml", committee, policies=dict.fromkeys(range(3), dropping))
    with serving_graph(params, probe, member=1):
        wait_until(lambda: probe.policy_readers() == {"pacman_policy_1"}, 20, "member 1's reader alone")
        actions = len(probe.actions)
        probe.publish_task(parameters=[2.5])
        wait_until(lambda: sum(a.member == 2 for a in probe.actions[actions:]) > 20, 30, "actions of member 2")
        wait_until(lambda: probe.policy_readers() == {"pacman_policy_2"}, 20, "member 2's reader alone")
        assert probe.describe("pacman_policy_0")["observe_standing_by"].read_only
