"""A committee that grows while it is deployed, over DDS: one launched graph for the module, its tests in order.

The committee: harness/tiny_committee.py's three members (0.5, 1.5, 2.5 m/s) with epsilon 0.25, so 1.0 and 2.1
lie outside every ball, with training states (a grow fine-tunes the nearest member from its critics), small
networks. The selector runs with ``grow: ask``, 400 fine-tuning steps saved every 100, no interval between
requests, one gate episode, and a margin of -1e9: the gate passes any candidate (its refusal is
tests/rl/test_grow.py's).

In order: the uncovered start-up task 1.0 is asked for (grow_1) and waits; ``pacman-ctl grow`` lists it;
``--accept`` trains it beside the graph, the launcher starts pacman_policy_3 and the next selection of 1.0 goes to
member 3, no other node restarted and the sim without a fault; 1.0 is not asked again; grow_2 (2.1) accepted,
its worker SIGKILLed: the request fails with the worker's exit, the graph keeps serving, and ``--retry`` resumes
from the worker's last save, if it had made one, and adds member 4; ``--undo 3`` is refused (not the last
member), ``--undo 4`` sends 2.1 back to member 2 and the launcher stops pacman_policy_4; a launcher started again
on the grown committee starts pacman_policy_3 from the plan. Apart from the graph: a selector whose max_members
is below its committee's K serves with growth off and says so in one line.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from harness.graph import REPO, Graph, Probe, wait_until, write_params
from harness.tiny_committee import build_committee
from pacman_msgs.msg import GrowRequest
from pacman_msgs.srv import Grow
from pacman_ros.committee.growth import staging_dir
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.nodes.qos import GROW_TOPIC, TOPIC_QOS
from pacman_ros.rl.grow import PROGRESS_NAME
from tests.support.commands import pacman_ctl

TIMEOUT = 240.0  # s for one grow (400 steps and two gate episodes of one torch thread) on a loaded 2-core machine
ALL_ACTIVE = r"\[launch\] .*all {} managed nodes active"


class Growing:
    """The launched graph, its params file, and every grow request state heard on /pacman/grow."""

    def __init__(self, committee: Path, params: Path, probe: Probe) -> None:
        self.committee, self.params, self.probe = committee, params, probe
        self.requests: list[GrowRequest] = []
        probe.node.create_subscription(GrowRequest, GROW_TOPIC, self.requests.append, TOPIC_QOS[GROW_TOPIC])
        self.graph = Graph(params)

    def state(self, request_id: str, state: str, after: int = 0, timeout_s: float = TIMEOUT) -> GrowRequest:
        """The first state ``state`` of ``request_id`` heard (from index ``after``); a failure says the rest."""

        def heard() -> GrowRequest | None:
            return next((r for r in self.requests[after:] if r.id == request_id and r.state == state), None)

        try:
            return wait_until(heard, timeout_s, f"{request_id} {state}")
        except AssertionError:
            said = [(r.id, r.state, r.steps_done, r.message) for r in self.requests]
            raise AssertionError(f"{request_id} never {state}: heard {said}\n{self.graph.output()[-4000:]}") from None

    def wait(self, condition: Callable[[], Any], timeout_s: float, what: str, poll_s: float = 0.02) -> Any:
        """wait_until, with the launcher's output in the failure."""
        try:
            return wait_until(condition, timeout_s, what, poll_s)
        except AssertionError as err:
            raise AssertionError(f"{err}\n{self.graph.output()[-6000:]}") from None

    def selected(self, member: int, after: int = 0) -> None:
        self.wait(
            lambda: any(s.member == member and s.covered for s in self.probe.selections[after:]),
            60,
            f"a covered selection of member {member}",
        )


@pytest.fixture(scope="module")
def growing(probe: Probe, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Growing]:
    tmp = tmp_path_factory.mktemp("grow")
    committee = build_committee(tmp / "committee", epsilon=0.25, hidden=(32, 32), training_state=True)
    params = write_params(tmp / "graph.yaml", committee, task_id="vel_1.000", k=3)
    doc = yaml.safe_load(params.read_text())
    doc["pacman_selector"]["ros__parameters"].update(
        {
            "grow": "ask",
            "grow_steps": 400,
            "grow_interval_s": 0.0,
            "grow_episodes": 1,
            "grow_margin": -1e9,
            "grow_save_every": 100,
        }
    )
    params.write_text(yaml.safe_dump(doc, sort_keys=False))
    started = Growing(committee, params, probe)
    try:
        started.graph.wait_line(ALL_ACTIVE.format(3), 90)
        yield started
    finally:
        probe.close()  # before the graph stops (harness.graph.Probe.close)
        started.graph.kill()


def test_an_uncovered_task_is_asked_for_and_waits_for_accept(growing: Growing) -> None:
    asked = growing.state("grow_1", "asked", timeout_s=60)
    assert asked.task_id == "vel_1.000" and list(asked.parameters) == [1.0] and asked.nearest in (0, 1)
    assert asked.member == -1 and asked.steps_total == 400
    assert "pacman-ctl grow --accept grow_1" in asked.message
    listed = pacman_ctl("grow")
    assert listed.returncode == 0 and "grow_1 asked: task vel_1.000" in listed.stdout, listed
    assert {r.state for r in growing.requests if r.id == "grow_1"} == {"asked"}, "training before --accept"


def test_accepted_it_trains_beside_the_graph_and_joins_as_member_3(growing: Growing, probe: Probe) -> None:
    graph = growing.graph
    before = {name: pid for name, pid in graph.pids().items()}
    lines, heard, selections = len(graph.lines), len(growing.requests), len(probe.selections)
    sim_before = growing.wait(lambda: probe.status("pacman_sim"), 30, "a status of the sim")
    accepted = pacman_ctl("grow", "--accept", "grow_1")
    assert accepted.returncode == 0 and "grow_1 training" in accepted.stdout, accepted
    progress = growing.state("grow_1", "training", after=heard)
    assert progress.steps_total == 400
    added = growing.state("grow_1", "added", after=heard)
    assert added.member == 3
    wait_until(lambda: any(r.id == "grow_1" and r.steps_done > 0 for r in growing.requests), 10, "progress heard")
    graph.wait_line(r"\[launch\] the committee grew: member 3", 60, after=lines)
    graph.wait_line(r"\[launch\] started pacman_policy_3", 60, after=lines)
    growing.selected(3, after=selections)
    wait_until(  # published again once member 3 serves
        lambda: any(r.id == "grow_1" and r.message == "member 3 serves vel_1.000" for r in growing.requests),
        30,
        "serves",
    )
    serving(growing, probe, 3)
    statuses = len(probe.statuses)
    manifest = load_manifest(growing.committee)
    assert manifest.k == 4 and manifest.members[3].grown_from == added.nearest
    assert manifest.members[3].grow_request == "grow_1" and list(manifest.members[3].representative) == [1.0]
    after = graph.pids()
    assert {name: after[name] for name in before} == before, "a node of the graph restarted"
    # Nothing lost: the sim (lock-step: a step waits for the selected member's answer) had no fault while member 3
    # joined, and its episodes went on (a wait past action_timeout on a loaded machine is counted, not a loss).
    sim = growing.wait(lambda: probe.status("pacman_sim", after=statuses), 30, "a status of the sim after the add")
    assert sim["faults"] == sim_before["faults"] and int(sim["steps"]) > int(sim_before["steps"]), (sim_before, sim)


def serving(growing: Growing, probe: Probe, member: int) -> None:
    """``member`` acts: the lock-step sim follows it and steps on its answers (two statuses a second apart say so).
    Read off the sim rather than the probe's recording of the actions, which falls behind the lock-step stream on
    a loaded machine, and whose reader may match a new member's writer late."""

    def following(after: int) -> dict[str, str] | None:
        status = probe.status("pacman_sim", after=after)
        return status if status is not None and status["selected_member"] == str(member) else None

    mark = len(probe.statuses)
    first = growing.wait(lambda: following(mark), 60, f"the sim following member {member}")
    mark = len(probe.statuses)
    growing.wait(
        lambda: (s := following(mark)) and int(s["steps"]) > int(first["steps"]), 60, f"member {member}'s steps"
    )


def test_the_task_grown_for_is_not_asked_again(growing: Growing, probe: Probe) -> None:
    heard, selections = len(growing.requests), len(probe.selections)
    probe.publish_task(parameters=[0.5])  # covered by member 0
    growing.selected(0, after=selections)
    probe.publish_task(parameters=[1.0])
    growing.selected(3, after=selections)
    assert not any(r.state == "asked" for r in growing.requests[heard:]), "1.0 asked for again"
    status = pacman_ctl("status")
    assert status.returncode == 0 and "grow (ask): grow_1 added, 400/400 steps" in status.stdout, status


def saved_steps(progress: Path) -> int:
    """The steps a worker's staging says it saved (0 before its first save)."""
    try:
        return int(json.loads(progress.read_text())["steps"])
    except (OSError, ValueError, KeyError):
        return 0


def worker_pid(request_id: str) -> int | None:
    """The grow worker of ``request_id`` (the selector's child), by its command line."""
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"pacman_ros.tools.grow_worker" in argv and request_id.encode() in argv:
            return int(entry.name)
    return None


def test_a_killed_worker_fails_its_request_and_a_retry_resumes(growing: Growing, probe: Probe) -> None:
    heard, selections = len(growing.requests), len(probe.selections)
    probe.publish_task(parameters=[2.1])  # outside every ball: member 2 (2.5) serves it meanwhile
    asked = growing.state("grow_2", "asked", after=heard, timeout_s=60)
    assert asked.nearest == 2
    # Accepted through ~/grow from this process (pacman-ctl's own start and exit take seconds on a loaded machine, and
    # a 400-step worker may be done by then), then killed at once: while it still imports, or after a save, which
    # stays (tests/rl/test_grow.py resumes a worker killed mid-way).
    accepted = probe.call(Grow, "/pacman_selector/grow", Grow.Request(command="accept", id="grow_2"))
    assert accepted.success, accepted.message
    pid = growing.wait(lambda: worker_pid("grow_2"), 30, "grow_2's worker", poll_s=0.002)
    os.kill(pid, signal.SIGKILL)
    saved = saved_steps(staging_dir(growing.committee, "grow_2") / PROGRESS_NAME)
    failed = growing.state("grow_2", "failed", after=heard)
    assert "exited with code -9" in failed.message, failed.message
    serving(growing, probe, 2)
    mark = len(growing.requests)
    retried = pacman_ctl("grow", "--retry", "grow_2")
    assert retried.returncode == 0 and "grow_2 training" in retried.stdout, retried
    if saved:  # killed after a save: the retry starts from it
        growing.wait(
            lambda: any(f"resumed from step {saved}" in r.message for r in growing.requests[mark:]),
            60,
            f"the retry resuming from the last save, step {saved}",
        )
    added = growing.state("grow_2", "added", after=heard)
    assert added.member == 4
    growing.selected(4, after=selections)


def test_undo_takes_the_last_grown_member_back_out(growing: Growing, probe: Probe) -> None:
    graph = growing.graph
    refused = pacman_ctl("grow", "--undo", "3")
    assert refused.returncode == 1 and "only the last member (4) can be removed" in refused.stderr, refused
    lines, selections = len(graph.lines), len(probe.selections)
    undone = pacman_ctl("grow", "--undo", "4")
    assert undone.returncode == 0 and "member 4 removed" in undone.stdout, undone
    wait_until(
        lambda: any(s.member == 2 and not s.covered for s in probe.selections[selections:]), 30, "2.1 back on member 2"
    )
    graph.wait_line(r"\[launch\] the committee no longer has member 4: stopping pacman_policy_4", 30, after=lines)
    graph.wait_line(r"\[launch\] pacman_policy_4 stopped", 60, after=lines)
    assert load_manifest(growing.committee).k == 4


def test_a_launcher_started_again_finds_the_grown_committee(growing: Growing, probe: Probe) -> None:
    growing.graph.kill()
    probe.withdraw_task()
    selections = len(probe.selections)
    growing.graph = Graph(growing.params)
    growing.graph.wait_line(r"\[launch\] started pacman_policy_3", 60)
    growing.graph.wait_line(ALL_ACTIVE.format(4), 90)
    growing.selected(3, after=selections)  # the start-up task 1.0, now member 3's
    assert re.search(r"K=4", growing.graph.output())


def test_a_bound_below_k_turns_growth_off_and_the_selector_serves(growing: Growing, tmp_path: Path) -> None:
    """max_members 2 with a committee of 4: one line, growth off, and the selector still selects."""
    log = tmp_path / "selector.log"
    with log.open("wb") as out:
        selector = subprocess.Popen(
            [sys.executable, "-m", "pacman_ros.nodes.selector", "--ros-args", "-r", "__ns:=/bound",
             "-p", f"committee:={growing.committee}", "-p", "grow:=ask", "-p", "max_members:=2",
             "-p", "task_id:=vel_1.000"],
            cwd=REPO, stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
        )  # fmt: skip
    try:
        wait_until(lambda: "selection 1: task vel_1.000 -> member 3" in log.read_text(), 60, "a selection")
        refusals = [line for line in log.read_text().splitlines() if "growth off" in line]
        assert len(refusals) == 1 and "max_members is 2, below the committee's K=4" in refusals[0], refusals
    finally:
        selector.terminate()
        assert selector.wait(timeout=20) == 0, log.read_text()[-3000:]
