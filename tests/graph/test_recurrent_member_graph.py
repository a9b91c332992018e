"""A recurrent ONNX member on the launched graph, over DDS: the policy node carries the member's state from one
observation to the next, starts it over at each episode's start, when the member is selected again after another
acted and after a checkpoint swap, and answers an observation sent again from the same state. Every stretch of its
recorded actions that starts at such a point matches the same member file stepped offline from zeros over the
recorded observations (1e-5).

The sim runs in real time at 100 Hz (allow_rate_mismatch: the family's period is 0.05 s) so that the probe records
the stream whole on a loaded machine; a stretch ends at the first step the probe missed, where the state is unknown.
A stretch starts only where the start-over step is known: a switch's first answer right after a step another member
answered, a swap's first answer on the step right after the one the node logged. A lagging probe loses samples, and
the first answer recorded after a lost one may not be where the state started over.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from harness.graph import Probe, serving_graph, wait_until, write_params
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.policy.onnx_member import load_listed_onnx
from pacman_ros.tasks.registry import get_family
from pacman_ros.tools import import_members
from tests.policy.test_import_members import actor, export
from tests.policy.test_recurrent_members import export as export_recurrent

FAMILY = get_family("halfcheetah_vel")
STRETCH = 20  # steps a compared stretch holds at least (or up to its episode's end)
# How often a wait scans the whole recording. A scan of a minute's recording (6,000 observations and actions) takes
# about 13 ms of Python under the GIL: polled every 20 ms, that is 40 % of a core taken from the probe's thread, which
# loses samples once it falls further behind than the writers' history (20 samples, 0.2 s at 100 Hz).
SCAN_S = 0.25


@pytest.fixture()
def committee(tmp_path: Path) -> Path:
    """Member 0 feed-forward (vel 0.5), member 1 recurrent (vel 2.5: the graph's task)."""
    export(actor(17), tmp_path / "plain.onnx", 17)
    export_recurrent(tmp_path / "rnn.onnx", ("obs", "h_in", "actions", "h_out"))
    members = [
        {"onnx": "plain.onnx", "input": "observation", "trained_for": [0.5]},
        {"onnx": "rnn.onnx", "input": "observation", "trained_for": [2.5]},
    ]
    spec = tmp_path / "members.yaml"
    spec.write_text(yaml.safe_dump({"family": FAMILY.name, "epsilon": 0.5, "members": members}))
    assert import_members.main([str(spec), str(tmp_path / "committee")]) == 0
    return tmp_path / "committee"


def stretches(
    actions: list, others: set[tuple[int, int]], swapped: set[tuple[int, int]], cuts: set[tuple[int, int]]
) -> list[list]:
    """Runs of member 1's actions (deduplicated by episode and step, in order) that start where the node starts the
    state over: an episode's step 0, the first step after ones another member answered with the step right before
    it among them, or a swap's first answer known to be its first (``swapped``). A run ends where a step is missing
    from the recording (lost by the probe: the state there is unknown) and at each swap's first recorded answer
    (``cuts``: the state started over there or before)."""
    by_step = {(a.episode, a.step): a for a in actions}
    runs, run = [], []
    previous = None
    for key in sorted(by_step):
        episode, step = key
        contiguous = previous is not None and previous == (episode, step - 1) and key not in cuts
        switched = previous is not None and previous < (episode, step - 1) and (episode, step - 1) in others
        if contiguous and run:
            run.append(by_step[key])
        else:
            if long_enough(run):
                runs.append(run)
            run = [by_step[key]] if step == 0 or switched or key in swapped else []
        previous = key
    if long_enough(run):
        runs.append(run)
    return runs


def long_enough(run: list) -> bool:
    """STRETCH steps, or up to its episode's last step (a swap or a switch late in an episode)."""
    return len(run) >= STRETCH or bool(run and run[-1].step == FAMILY.max_episode_steps - 1)


def test_a_recurrent_member_acts_with_its_state_carried_and_started_over(
    committee: Path, tmp_path: Path, probe: Probe
) -> None:
    params = write_params(
        tmp_path / "graph.yaml",
        committee,
        task_id="vel_2.500",
        k=2,
        sim={"mode": "realtime", "rate_hz": 100.0, "allow_rate_mismatch": True},
    )
    mark, seen = len(probe.actions), len(probe.observations)  # the module's probe may hold earlier graphs' too

    def ours() -> list:
        return [a for a in probe.actions[mark:] if a.member == 1]

    def keys() -> list[tuple[int, int]]:
        return [(a.episode, a.step) for a in ours()]

    (entry,) = [m for m in load_manifest(committee).members if m.index == 1]

    swapped: set[tuple[int, int]] = set()  # a swap's first answer, where it is on the step after the logged one
    cuts: set[tuple[int, int]] = set()  # every swap's first recorded answer

    def runs() -> list[list]:
        observations = {(o.episode, o.step) for o in probe.observations[seen:]}
        others = {(a.episode, a.step) for a in probe.actions[mark:] if a.member == 0}
        found = stretches(ours(), others, swapped, cuts)
        return [r for r in found if all((a.episode, a.step) in observations for a in r)]

    with serving_graph(params, probe, member=1) as graph:
        wait_until(
            lambda: any(r[0].step == 0 for r in runs()), 60, f"{STRETCH} steps of member 1 from a step 0", SCAN_S
        )
        for _ in range(5):  # a switch back on an episode's start, or with its first answer lost, proves nothing: again
            probe.publish_task(parameters=[0.5])  # member 0 acts for a while
            others = len(probe.actions)
            wait_until(lambda: sum(a.member == 0 for a in probe.actions[others:]) > 30, 30, "actions of member 0")
            back = len(probe.actions)
            probe.publish_task(parameters=[2.5])  # member 1 again, within an episode
            wait_until(lambda: sum(a.member == 1 for a in probe.actions[back:]) > 60, 30, "member 1 again")
            if any(r[0].step != 0 for r in runs()):
                break
        # A swap (to the same file: the weights are checked and put in place all the same) starts the state over too.
        # Beside busy loops the probe may miss the first answer after a swap or samples of the stretch after it: then
        # it swaps again.
        recorded = set()
        for _ in range(6):
            lines = len(graph.lines)
            assert probe.set_checkpoint(1, str(committee / entry.onnx)).successful
            line = graph.wait_line(
                r"\[pacman_policy_1\] .*checkpoint swapped at episode (\d+) step (\d+)", 20, after=lines
            )
            at = (int(line.group(1)), int(line.group(2)))
            first = wait_until(
                lambda: min((k for k in keys() if k > at), default=None), 20, "an answer after the swap", SCAN_S
            )
            cuts.add(first)
            if first not in ((at[0], at[1] + 1), (at[0] + 1, 0)):  # the answers before it were lost: where it started
                continue  # over is unknown
            swapped.add(first)
            try:
                wait_until(lambda: any(r[0] == first for r in [[(a.episode, a.step) for a in r] for r in runs()]), 30,
                           f"{STRETCH} steps of member 1 after the swap", SCAN_S)  # fmt: skip
            except AssertionError:
                continue
            recorded.add(first)
            break
        assert recorded, f"no swap's first answer and {STRETCH} steps after it recorded whole in 6 swaps"
        statuses = len(probe.statuses)
        status = probe.active_status("pacman_policy_1", after=statuses)  # sent after the switch back and the swap
    # at least a step 0, the switch back and the swap (and the first answer, unless it was a step 0)
    assert status["recurrent"] == "True" and int(status["state_resets"]) >= 3, status

    compared = runs()
    starts = [(r[0].episode, r[0].step) for r in compared]
    assert any(s[1] == 0 for s in starts) and any(s[1] != 0 and s not in swapped for s in starts), starts
    assert recorded <= set(starts), (recorded, starts)
    observations = {(o.episode, o.step): np.array(o.observation) for o in probe.observations[seen:]}
    offline = load_listed_onnx(committee, entry, FAMILY)
    for run in compared:
        offline.reset_state()
        for action in run:
            expected = offline.act(observations[(action.episode, action.step)], np.array([2.5]))
            gap = np.max(np.abs(np.array(action.action) - expected))
            assert gap <= 1e-5, (run[0].episode, run[0].step, action.episode, action.step, gap)
