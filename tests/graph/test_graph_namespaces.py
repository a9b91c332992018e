"""Several robots on one DDS domain: two full graphs under /robot1 and /robot2, one committee directory
serving both, each deaf to the other's tasks, selections and actions."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from harness.graph import Graph, Probe, wait_until, write_params
from pacman_ros.tools.launch import main as launch_main
from tests.support.commands import pacman_ctl, run_main


@pytest.fixture(scope="module")
def robots(tmp_path_factory: pytest.TempPathFactory, committee: Path) -> Iterator[dict[str, Probe]]:
    """robot1 starts on vel_0.500 (member 0), robot2 on vel_2.500 (member 2); one probe in each namespace."""
    tmp = tmp_path_factory.mktemp("robots")
    probes = {ns: Probe(namespace=f"/{ns}") for ns in ("robot1", "robot2")}
    graphs = [
        Graph(write_params(tmp / f"{ns}.yaml", committee, task_id=task), "--namespace", ns)
        for ns, task in (("robot1", "vel_0.500"), ("robot2", "vel_2.500"))
    ]
    try:
        for (ns, probe), member in zip(probes.items(), (0, 2)):
            wait_until(lambda: any(a.member == member for a in probe.actions[-20:]), 60, f"{ns}'s member {member}")
            wait_until(lambda: probe.selections, 20, f"{ns}'s latched selection")  # may follow the actions
        yield probes
    finally:
        for probe in probes.values():  # before the graphs stop (Probe.close)
            probe.close()
        for graph in graphs:
            graph.kill()


def test_each_robot_serves_its_own_start_task(robots: dict[str, Probe]) -> None:
    assert robots["robot1"].selections[-1].task_id == "vel_0.500"
    assert robots["robot2"].selections[-1].task_id == "vel_2.500"
    assert {a.member for a in robots["robot2"].actions} == {2}, "robot2 never sees robot1's member 0 act"


def test_a_task_for_one_robot_does_not_reach_the_other(robots: dict[str, Probe], probe: Probe) -> None:
    r1, r2 = robots["robot1"], robots["robot2"]
    seen1, seen2, seen_root = len(r1.selections), len(r2.selections), len(probe.selections)
    r1.publish_task(task_id="vel_1.500")
    wait_until(lambda: any(s.member == 1 for s in r1.selections[seen1:]), 20, "robot1 selecting member 1")
    mark = len(r2.actions)
    wait_until(lambda: len(r2.actions) > mark + 50, 20, "robot2 still acting")
    assert len(r2.selections) == seen2, "robot2's selector did not take robot1's task"
    assert {a.member for a in r2.actions[mark:]} == {2}
    assert len(probe.selections) == seen_root, "nothing reached the root namespace's /pacman/selection"


def test_pacman_ctl_in_a_namespace_drives_that_robot(robots: dict[str, Probe]) -> None:
    done = pacman_ctl("--namespace", "robot2", "task", "--id", "vel_0.450")
    assert done.returncode == 0 and "member 0" in done.stdout, done
    # The service answers before the latched selection reaches this process: wait for it.
    wait_until(
        lambda: robots["robot2"].selections and robots["robot2"].selections[-1].task_id == "vel_0.450",
        20,
        "robot2's selection of vel_0.450",
    )
    assert robots["robot1"].selections[-1].task_id != "vel_0.450"


def test_a_bad_namespace_is_refused_before_anything_starts(tmp_path: Path, committee: Path) -> None:
    params = write_params(tmp_path / "graph.yaml", committee)
    for bad in ("robot 1", "1robot", "a//b__c"):
        done = run_main(launch_main, [str(params), "--namespace", bad, "--dry-run"], "pacman-launch")
        assert done.returncode == 2 and "namespace" in done.stderr and "started" not in done.stdout, done
