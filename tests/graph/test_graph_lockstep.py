"""The lock-step graph (sim, selector, three policies) started by pacman-launch, over real DDS."""

from __future__ import annotations

import collections
import re
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from harness.graph import REPO, Graph, Probe, serving_graph, wait_until, write_params
from harness.tiny_committee import member_checkpoint
from pacman_ros.nodes.sim_reset import started_episode
from pacman_ros.policy.inference import Policy, load_policy
from pacman_ros.rl.ensemble_checkpoint import init_policy_checkpoint
from pacman_ros.tasks.registry import get_family
from pacman_ros.tools.launch_plan import WILDCARDS, read_params_file
from tests.support.commands import pacman_ctl

LATE_STEPS = 10  # lock-step steps after a switch in which the deselected member may still answer
WAITED = re.compile(r"\[pacman_sim\] .*no action from member (\d+) for episode \d+ step \d+ within")
SWITCH = r"\[pacman_sim\] .*selection (\d+): member (\S+) -> {member}, task {task}, at episode (\d+) step (\d+)"


@pytest.fixture(scope="module")
def graph(committee: Path, tmp_path_factory: pytest.TempPathFactory, probe: Probe) -> Iterator[Graph]:
    # A long action timeout: the tests count the sim's timeouts, and a loaded machine must not cause one.
    params = write_params(
        tmp_path_factory.mktemp("lockstep") / "graph.yaml", committee, task_id="vel_1.500", sim={"action_timeout": 2.0}
    )
    with serving_graph(params, probe) as g:
        yield g
        probe.close()  # before the graph stops (Probe.close)


def policy_of(committee: Path, member: int, name: str | None = None):
    path = committee / "members" / (name or f"member_{member}.safetensors")
    return load_policy(path)


def answered(probe: Probe, actions: Callable[[], list], timeout_s: float = 30):
    """One of ``actions()`` (asked again at each look) and the recorded observation it answers: the first whose
    observation the probe holds (a probe starved on a loaded machine loses samples: qos.CONTROL keeps 20)."""
    return wait_until(
        lambda: next(((a, o) for a in actions() if (o := observation_at(probe, a.episode, a.step))), None),
        timeout_s,
        "an action whose observation the probe recorded",
    )


def observation_at(probe: Probe, episode: int, step: int):
    """The recorded observation (episode, step) that a policy answers, or None (not recorded yet)."""
    return next(
        (
            o
            for o in reversed(probe.observations)
            if o.episode == episode and o.step == step and not (o.terminated or o.truncated)
        ),
        None,
    )


def test_lockstep_graph_runs_episodes_and_publishes_results(graph: Graph, probe: Probe) -> None:
    start = len(probe.episodes)
    wait_until(lambda: len(probe.episodes) - start >= 2, 30, "two episode results")
    for result in probe.episodes[start : start + 2]:
        assert result.length == get_family("halfcheetah_vel").max_episode_steps
        assert result.member == 1 and result.task_id == "vel_1.500"
        assert np.isfinite(result.episode_return)


def test_new_task_switches_member_within_one_control_step(graph: Graph, probe: Probe, committee: Path) -> None:
    # Lock step: after a switch the sim takes its next step only on the new member's answer to the current one.
    # So every observation past the switch says member 2 answered, and every wait the sim gave up on past the
    # switch was a wait on member 2. Neither needs the probe to record every sample: beside two busy loops it
    # loses most of the 1,000 steps/s stream (the writers keep 20 samples, qos.CONTROL), so the recorded
    # actions are checked only for what a lost sample cannot fake (the old member's late answers, the new
    # member's parameters).
    lines, actions, selections = len(graph.lines), len(probe.actions), len(probe.selections)
    probe.publish_task(parameters=[2.5])
    selection = wait_until(
        lambda: next((s for s in probe.selections[selections:] if s.member == 2), None), 20, "selection of member 2"
    )
    assert selection.task_id == "vel_2.500" and selection.covered and list(selection.parameters) == [2.5]
    switch = graph.wait_line(SWITCH.format(member=2, task="vel_2.500"), 20, after=lines)
    episode, step = int(switch.group(3)), int(switch.group(4))
    wait_until(
        lambda: (probe.observations[-1].episode, probe.observations[-1].step) > (episode, step + LATE_STEPS),
        20,
        "the sim's steps past the switch",
    )
    wait_until(lambda: sum(a.member == 2 for a in probe.actions[actions:]) > 20, 20, "actions of member 2")
    statuses = len(probe.statuses)
    after = wait_until(lambda: probe.status("pacman_sim", after=statuses), 20, "a sim status after the switch")
    assert after["selected_member"] == "2", after
    # Beside busy loops a live policy can take longer than the 2 s action_timeout, so the sim's timeout count may
    # grow (seen once). A timeout past the switch that names member 1 would mean the switch did not take at once.
    switched_at = next(i for i in range(lines, len(graph.lines)) if switch.re.search(graph.lines[i]))
    waited = [int(m.group(1)) for line in list(graph.lines)[switched_at:] if (m := WAITED.search(line))]
    assert set(waited) <= {2}, waited
    window = probe.actions[actions:]
    # The old member stops answering right after the switch. Its deselection comes from the selector, its
    # observations from the sim: nothing orders the two, so on a loaded machine it may still answer a few
    # lock-step steps (milliseconds) after the switch (three, seen beside a training run); the sim takes none.
    old = [(a.episode, a.step) for a in window if a.member == 1]
    assert all(s <= (episode, step + LATE_STEPS) for s in old), (episode, step, old[-5:])
    # The new member acts on the new task's parameters.
    later, observation = answered(
        probe, lambda: [a for a in probe.actions[actions:] if a.member == 2 and (a.episode, a.step) > (episode, step)]
    )
    expected = policy_of(committee, 2).act(np.array(observation.observation), np.array([2.5]))
    np.testing.assert_allclose(np.array(later.action), expected, rtol=0, atol=1e-12)


def test_checkpoint_swap_mid_episode_loses_no_step(graph: Graph, probe: Probe, committee: Path) -> None:
    probe.publish_task(parameters=[2.5])  # on its own, not after the switch test: member 2 on 2.5 m/s
    wait_until(
        lambda: (
            probe.selections and probe.selections[-1].member == 2 and list(probe.selections[-1].parameters) == [2.5]
        ),
        20,
        "member 2 selected on 2.5",
    )
    # The swap under test ends on member_2_v2 (the next test expects it). A swap that fell on an episode boundary,
    # or whose episode the probe recorded too little of, is tried again, on member_2_v3 and back.
    files = [member_checkpoint(committee / "members" / f"member_2_v{v}.safetensors", seed=40 + v) for v in (2, 3)]
    current = policy_of(committee, 2)
    for attempt in range(SWAP_ATTEMPTS):
        fresh = files[attempt % 2]
        checked = swap_mid_episode(graph, probe, current, fresh, np.array([2.5]))
        current = load_policy(fresh)
        if checked:
            break
    else:
        raise AssertionError(f"no swap in {SWAP_ATTEMPTS} tries fell mid-episode with both sides recorded")
    if fresh != files[0]:
        assert probe.set_checkpoint(2, str(files[0])).successful


SWAP_ATTEMPTS = 3
SWAPPED = r"\[pacman_policy_2\] .*checkpoint swapped at episode (\d+) step (\d+): \S+ -> {sha}"


def swap_mid_episode(graph: Graph, probe: Probe, old: Policy, fresh: Path, theta: np.ndarray) -> bool:
    """Swap member 2 to ``fresh`` mid-episode and check that episode: every step taken, by member 2, with the old
    weights up to the step the policy node logs as the swap's and the new ones after.

    The sim's own account (its episode result) says no step was lost; the recorded actions say which weights
    answered. A probe starved on a loaded machine loses part of the 1,000 steps/s stream (the writers keep 20
    samples, qos.CONTROL), so the weights are checked on the steps it recorded, which must include some on each
    side of the swap. False: try again (the swap fell on a boundary, or a side is missing). How long a swap holds
    a step is no check here (a loaded machine can stall a live policy past the sim's action_timeout):
    bench/bench_graph.py measures the longest step interval around a swap."""
    new = load_policy(fresh)
    length = get_family("halfcheetah_vel").max_episode_steps
    actions, episodes = len(probe.actions), len(probe.episodes)
    # A new target switches live, within the running episode: swap in the next one, which member 2 plays whole.
    selected_in = probe.observations[-1].episode
    wait_until(
        lambda: probe.observations[-1].episode > selected_in and 50 < probe.observations[-1].step < 150,
        60,  # an episode to end and half of the next: on a loaded machine the lock-step graph steps slowly
        "mid-episode of an episode member 2 played from its start",
    )
    lines = len(graph.lines)
    result = probe.set_checkpoint(2, str(fresh))
    assert result.successful, result.reason
    swap = graph.wait_line(SWAPPED.format(sha=new.sha256[:12]), 20, after=lines)
    episode, step = int(swap.group(1)), int(swap.group(2))  # the last step the old weights answered
    if not 0 <= step < length - 1:
        print(f"the swap fell on the boundary of episode {episode} (step {step}); trying again")
        return False
    ended = wait_until(
        lambda: next((r for r in probe.episodes[episodes:] if r.episode >= episode), None), 60, "the swap episode's end"
    )
    if ended.episode != episode:
        print(f"the probe lost episode {episode}'s result; trying again")
        return False
    assert ended.length == length and ended.member == 2, ended
    statuses = len(probe.statuses)  # a status from now on is one from after the swap
    wait_until(lambda: any(a.episode > episode for a in probe.actions[-50:]), 60, "the recording past the swap episode")

    def weights(action, state) -> str:
        obs, act = np.array(state.observation), np.array(action.action)
        return (
            "new"
            if np.allclose(act, new.act(obs, theta), rtol=0, atol=1e-12)
            else "old"
            if np.allclose(act, old.act(obs, theta), rtol=0, atol=1e-12)
            else "?"
        )

    answers = [a for a in probe.actions[actions:] if a.episode == episode]
    assert all(a.member == 2 for a in answers), sorted({a.member for a in answers})
    used: dict[int, list[str]] = collections.defaultdict(list)  # step -> the weights of each answer, in order
    for action in answers:
        if (state := observation_at(probe, episode, action.step)) is not None:
            used[action.step].append(weights(action, state))
    # Up to the swap, the old weights; after it, the new. At the swap's step the sim may have sent its observation
    # again and had it answered again by the new weights: it takes the first answer, the old one.
    for at, kinds in used.items():
        later = {"old"} if at < step else {"new"} if at > step else {"old", "new"}
        assert kinds[0] == ("old" if at <= step else "new") and set(kinds[1:]) <= later, (at, step, kinds)
    sides = (sum(len(u) for s, u in used.items() if s <= step), sum(len(u) for s, u in used.items() if s > step))
    print(f"swap at episode {episode} step {step}: {sides[0]} old and {sides[1]} new answers of {length} recorded")
    if not all(sides):
        return False
    status = wait_until(lambda: probe.status("pacman_policy_2", after=statuses), 20, "a policy status")
    assert status["sha256"] == new.sha256 and status["checkpoint"] == str(fresh)
    return True


def test_bad_checkpoints_are_refused_and_the_old_one_keeps_acting(
    graph: Graph, probe: Probe, committee: Path, tmp_path: Path
) -> None:
    current = load_policy(committee / "members" / "member_2_v2.safetensors")
    truncated = committee / "members" / "truncated.safetensors"
    data = (committee / "members" / "member_2.safetensors").read_bytes()
    truncated.write_bytes(data[: len(data) // 2])
    wrong_dims = init_policy_checkpoint(
        committee / "members" / "wrong_dims.safetensors", family="halfcheetah_vel", obs_dim=5, act_dim=6, param_dim=1
    )
    outside = member_checkpoint(tmp_path / "elsewhere.safetensors", seed=7)
    for path, reason in (
        (truncated, ""),
        (wrong_dims, "obs_dim"),
        (outside, "outside the allowed"),
        (committee / "members" / "missing.safetensors", ""),
    ):
        result = probe.set_checkpoint(2, str(path))
        assert not result.successful and reason in result.reason and result.reason, (path, result.reason)
    start = len(probe.actions)
    wait_until(lambda: len(probe.actions) - start > 20, 10, "more actions")
    action, observation = answered(probe, lambda: probe.actions[start + 10 :])  # newer ones too, if some are lost
    np.testing.assert_allclose(
        np.array(action.action), current.act(np.array(observation.observation), np.array([2.5])), atol=1e-12
    )


def test_malformed_descriptors_are_refused_and_the_selection_stays(graph: Graph, probe: Probe) -> None:
    selections, statuses = len(probe.selections), len(probe.statuses)
    for descriptor, reason in (
        (dict(parameters=[float("nan")]), "finite"),
        (dict(parameters=[1.0, 2.0]), "expects 1"),
        (dict(task_id="run-fast"), "unknown task id"),
        (dict(), "empty task descriptor"),
        (dict(parameters=[1.0], family="humanoid_dir"), "this committee serves"),
    ):
        count = len(probe.events("pacman_selector: descriptor", after=statuses))
        probe.publish_task(**descriptor)
        wait_until(
            lambda: len(probe.events("pacman_selector: descriptor", after=statuses)) > count,
            10,
            f"the refusal of {descriptor}",
        )
        event = probe.events("pacman_selector: descriptor", after=statuses)[-1]
        assert event.level == b"\x02" and reason in event.message, event.message
    mark = len(probe.statuses)
    status = wait_until(lambda: probe.status("pacman_selector", after=mark), 20, "a selector status")
    assert status["member"] == "2" and status["refused"] != "0"
    assert len(probe.selections) == selections


def test_a_user_label_names_the_task_and_a_mismatched_id_is_refused(graph: Graph, probe: Probe) -> None:
    """Issue 17: an id the family does not know, with parameters, is the user's label through the whole graph."""
    selections, episodes, statuses = len(probe.selections), len(probe.episodes), len(probe.statuses)
    probe.publish_task(task_id="my fast run", parameters=[2.5])
    selection = wait_until(lambda: probe.selections[selections:] and probe.selections[-1], 20, "the labelled selection")
    assert selection.task_id == "my fast run" and selection.member == 2 and list(selection.parameters) == [2.5]
    result = wait_until(
        lambda: next((r for r in probe.episodes[episodes:] if r.task_id == "my fast run"), None),
        60,
        "an episode result under the label",
    )
    assert result.member == 2
    probe.publish_task(task_id="vel_0.500", parameters=[2.5])
    wait_until(lambda: probe.events("pacman_selector: descriptor", after=statuses), 10, "the mismatch's refusal")
    event = probe.events("pacman_selector: descriptor", after=statuses)[-1]
    assert "expected an id and params that agree" in event.message, event.message
    assert probe.selections[-1].task_id == "my fast run"


def test_ctl_task_swap_status_echo(graph: Graph, probe: Probe, committee: Path) -> None:
    done = pacman_ctl("task", "--params", "0.4")
    assert done.returncode == 0 and "member 0 (member_0)" in done.stdout and "covered" in done.stdout, done
    refused = pacman_ctl("task", "--params", "7")
    assert refused.returncode == 1 and "must lie in [0.0, 3.0]" in refused.stderr, refused
    shutil.copy(committee / "members" / "member_0.safetensors", committee / "members" / "member_0_copy.safetensors")
    copy = committee / "members" / "member_0_copy.safetensors"
    swapped = pacman_ctl("swap", "--member", "0", "--checkpoint", str(copy))
    assert swapped.returncode == 0, swapped
    bad = pacman_ctl("swap", "--member", "0", "--checkpoint", "/etc/hostname")
    assert bad.returncode == 1 and "outside the allowed checkpoint directories" in bad.stderr, bad
    status = pacman_ctl("status")
    assert status.returncode == 0 and "not heard" not in status.stderr, status
    assert re.search(r"selection \d+: task vel_0.400 -> member 0", status.stdout), status.stdout
    assert "member_0_copy.safetensors" in status.stdout and "lockstep" in status.stdout
    echo = pacman_ctl("echo", "/pacman/selection", "--count", "1", "--timeout", "20")
    assert echo.returncode == 0 and "member_name: member_0" in echo.stdout, echo
    usage = pacman_ctl("task")
    assert usage.returncode == 2 and "one of the arguments --id --params --description is required" in usage.stderr


def test_reset_service_ends_the_episode_and_starts_the_next(graph: Graph, probe: Probe) -> None:
    wait_until(lambda: probe.observations and 20 < probe.observations[-1].step < 150, 30, "mid-episode")
    episodes, observations = len(probe.episodes), len(probe.observations)
    response = probe.reset_sim()
    assert response.success, response.message
    started = started_episode(response.message)
    with pytest.raises(ValueError, match="not the answer of a successful reset"):
        started_episode("the control loop did not reset within 5 s")
    cut = wait_until(
        lambda: next((r for r in probe.episodes[episodes:] if r.length < 200), None), 30, "the cut episode"
    )
    assert 0 < cut.length < 200 and cut.episode == started - 1
    # The new episode runs past its start: one of its observations, or its own result once it ends. A busy probe
    # records the control stream late and in part (depth 20: an episode can pass unseen), its results in full.
    wait_until(
        lambda: (
            any(o.episode == started and o.step > 5 for o in probe.observations[observations:])
            or any(r.episode == started and r.length > 5 for r in probe.episodes[episodes:])
        ),
        60,
        "the new episode",
    )


ROS_OWN = {"use_sim_time", "start_type_description_service"}  # declared by rclpy itself


def test_every_parameter_is_described_and_the_params_files_use_only_declared_ones(graph: Graph, probe: Probe) -> None:
    declared: dict[str, set[str]] = {}
    for node in ("pacman_sim", "pacman_selector", "pacman_policy_0"):
        descriptors = probe.describe(node)
        for name, descriptor in descriptors.items():
            assert name in ROS_OWN or descriptor.description, f"{node}: parameter {name} has no description"
        declared[node] = set(descriptors) - ROS_OWN
    assert {"committee", "member", "checkpoint", "allowed_checkpoint_dirs"} <= declared["pacman_policy_0"]
    assert probe.describe("pacman_policy_0")["member"].read_only
    files = sorted((REPO / "params").glob("*.yaml"))
    assert files, "params/ holds the deployments' parameter files"
    for path in files:
        for section, params in read_params_file(path).items():
            if section == "pacman_robot_bridge":
                continue  # not in this graph: tests/robot/test_robot_graph.py checks its parameters
            if section in WILDCARDS:
                known = set().union(*declared.values())
            else:
                known = declared["pacman_policy_0" if section.startswith("pacman_policy_") else section]
            assert set(params) <= known, f"{path.name}: {section} sets undeclared {set(params) - known}"


def test_by_default_every_member_keeps_its_observation_reader_while_standing_by(graph: Graph, probe: Probe) -> None:
    everyone = {f"pacman_policy_{k}" for k in range(3)}  # observe_standing_by's default, true
    wait_until(lambda: probe.policy_readers() == everyone, 10, "a reader in every policy process")


def test_launcher_stops_the_graph_cleanly(graph: Graph) -> None:
    pids = graph.pids()
    assert len(pids) == 5
    assert graph.stop() == 0, graph.output()[-3000:]
    assert "[launch] all nodes stopped" in graph.output()
