"""Recurrent ONNX members: state inputs paired with outputs (by name, or by the members file's ``state``), the state
carried by OnnxPolicy.act, reset to zeros and rewound, and the policy node's rule of when it starts over
(nodes/recurrent_state.py: an episode's start, a member switch, a swap, an observation sent again), checked
against the same module stepped in torch. Refused by name: a state input of a symbolic shape, one that pairs with
no output. The exporters' own recurrent files: tests/policy/test_real_exporters.py."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from pacman_ros.committee.manifest import load_manifest
from pacman_ros.nodes.recurrent_state import StateKeeper
from pacman_ros.policy.onnx_member import OnnxPolicy, load_listed_onnx, state_partner
from pacman_ros.rl.evaluate import run_episodes
from pacman_ros.sim.env import make_env
from pacman_ros.tasks.registry import get_family
from pacman_ros.tools import import_members

FAMILY = get_family("halfcheetah_vel")  # 17 observations, 6 actions
HIDDEN = 8


class Recurrent(torch.nn.Module):
    """h' = tanh(obs W + h U), actions = tanh(h' V): the state changes every step and the actions depend on it."""

    def __init__(self, seed: int = 0) -> None:
        super().__init__()
        torch.manual_seed(seed)
        self.w, self.u = torch.nn.Linear(17, HIDDEN), torch.nn.Linear(HIDDEN, HIDDEN)
        self.v = torch.nn.Linear(HIDDEN, 6)

    def forward(self, obs: torch.Tensor, h_in: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = torch.tanh(self.w(obs) + self.u(h_in))
        return torch.tanh(self.v(h)), h


def export(path: Path, names: tuple[str, str, str, str], dynamic_state: bool = False) -> Path:
    obs, h_in, actions, h_out = names
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            Recurrent(),
            (torch.zeros(1, 17), torch.zeros(1, HIDDEN)),
            str(path),
            dynamo=False,
            input_names=[obs, h_in],
            output_names=[actions, h_out],
            dynamic_axes={h_in: {0: "batch"}, h_out: {0: "batch"}} if dynamic_state else None,
        )
    return path


def imported(tmp_path: Path, file: Path, **fields: object) -> OnnxPolicy:
    member = {"onnx": file.name, "input": "observation", "trained_for": [[1.0]], **fields}
    spec = tmp_path / "members.yaml"
    spec.write_text(yaml.safe_dump({"family": FAMILY.name, "epsilon": 0.5, "members": [member]}))
    assert import_members.main([str(spec), str(tmp_path / "out")]) == 0
    (entry,) = load_manifest(tmp_path / "out").members
    return load_listed_onnx(tmp_path / "out", entry, FAMILY)


def torch_steps(observations: np.ndarray, starts: set[int]) -> np.ndarray:
    """The module stepped in torch over ``observations``, its state zeroed before every index in ``starts``."""
    model, h, actions = Recurrent(), torch.zeros(1, HIDDEN), []
    with torch.no_grad():
        for i, obs in enumerate(observations):
            if i in starts:
                h = torch.zeros(1, HIDDEN)
            a, h = model(torch.tensor(obs[None], dtype=torch.float32), h)
            actions.append(a[0].numpy())
    return np.stack(actions)


def test_state_pairs_by_name() -> None:
    assert [state_partner(n) for n in ("h_in", "c_in", "hidden_in_0", "in.state", "H_IN")] == [
        "h_out",
        "c_out",
        "hidden_out_0",
        "out.state",
        "H_OUT",
    ]
    assert [state_partner(n) for n in ("obs", "input", "inside", "in_x_in")] == [None] * 4


def test_a_recurrent_member_carries_its_state_and_resets_it(tmp_path: Path) -> None:
    policy = imported(tmp_path, export(tmp_path / "rnn.onnx", ("obs", "h_in", "actions", "h_out")))
    assert policy.recurrent and [(p.input, p.output, p.shape) for p in policy.meta.state] == [
        ("h_in", "h_out", (1, HIDDEN))
    ]
    observations = np.random.default_rng(0).normal(size=(12, 17))
    expected = torch_steps(observations, {0, 7})
    got = []
    for i, obs in enumerate(observations):
        if i == 7:
            policy.reset_state()
        got.append(policy.act(obs, np.zeros(1)))
    assert np.max(np.abs(np.stack(got) - expected)) <= 1e-5
    assert np.max(np.abs(expected[1] - torch_steps(observations[1:2], {0})[0])) > 1e-3  # the state matters
    policy.rewind()  # back to before the last step: the same answer again
    assert np.max(np.abs(policy.act(observations[-1], np.zeros(1)) - expected[-1])) <= 1e-5
    with pytest.raises(ValueError, match="one observation at a time"):
        policy.act(observations[:2], np.zeros((2, 1)))


def test_the_node_starts_over_at_episodes_switches_and_swaps_and_answers_a_resend_alike(tmp_path: Path) -> None:
    """StateKeeper as the policy node drives it, on (episode, step) as the sim stamps them."""
    policy = imported(tmp_path, export(tmp_path / "rnn.onnx", ("obs", "h_in", "actions", "h_out")))
    keeper = StateKeeper()
    # (episode, step, what happens before it): a resend of step 1, a new episode, a switch away and back, a swap
    stamps = [(0, 0, ""), (0, 1, ""), (0, 1, "resend"), (0, 2, ""), (1, 0, ""), (1, 1, ""), (1, 2, "switch"),
              (1, 3, ""), (2, 5, ""), (2, 6, "swap"), (2, 7, "")]  # fmt: skip
    observations = np.random.default_rng(1).normal(size=(len(stamps), 17))
    for i, (_, _, event) in enumerate(stamps):
        if event == "resend":
            observations[i] = observations[i - 1]
    rows, starts = [], set()
    for i, (episode, step, event) in enumerate(stamps):
        if event in ("switch", "swap"):
            keeper.start_over()
        keeper.before_step(policy, episode, step)
        rows.append(policy.act(observations[i], np.zeros(1)))
        keeper.stepped(episode, step)
        if event != "resend" and (step == 0 or event or i == 0 or episode != stamps[i - 1][0]):
            starts.add(i)
    reference_rows = [i for i, s in enumerate(stamps) if s[2] != "resend"]
    expected = torch_steps(observations[reference_rows], {reference_rows.index(i) for i in starts})
    got = np.stack(rows)
    assert np.max(np.abs(got[reference_rows] - expected)) <= 1e-5
    assert np.max(np.abs(got[2] - got[1])) <= 1e-6  # the resend: the first answer again, the state moved once
    assert keeper.resets == len(starts) == 5  # steps 0 of episodes 0 and 1, the switch, episode 2, the swap


def test_a_feed_forward_policy_is_left_alone() -> None:
    class Plain:
        def reset_state(self) -> None:
            raise AssertionError("a policy without state is never reset")

    keeper = StateKeeper()
    keeper.before_step(Plain(), 0, 0)
    assert keeper.resets == 0


def test_state_named_in_the_members_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    file = export(tmp_path / "memory.onnx", ("obs", "memory", "actions", "memory_next"))
    line = refused(tmp_path, file, {"input_name": "obs"}, capsys)
    assert "'memory' is neither the observation ('obs') nor a recurrent state" in line and "state:" in line
    policy = imported(tmp_path, file, state={"memory": "memory_next"})
    assert [(p.input, p.output) for p in policy.meta.state] == [("memory", "memory_next")]


def refused(tmp_path: Path, file: Path, fields: dict, capsys: pytest.CaptureFixture[str]) -> str:
    member = {"onnx": file.name, "input": "observation", "trained_for": [[1.0]], **fields}
    spec = tmp_path / "members.yaml"
    spec.write_text(yaml.safe_dump({"family": FAMILY.name, "epsilon": 0.5, "members": [member]}))
    capsys.readouterr()
    assert import_members.main([str(spec), str(tmp_path / "out")]) == 2
    line = capsys.readouterr().err.strip()
    assert line.startswith("pacman-import: ") and "\n" not in line and str(file) in line, line
    assert not (tmp_path / "out").exists()
    return line


@pytest.mark.parametrize(
    ("names", "dynamic", "fields", "words"),
    [
        (("obs", "h_in", "actions", "h_out"), True, {}, ("state input 'h_in' has shape ['batch', 8]", "fixed")),
        (("obs", "memory", "actions", "next"), False, {}, ("one input", "'obs', 'memory'", "state:")),
        (("obs", "h_in", "actions", "h_out"), False, {"state": {"h_in": "h_next"}}, ("'h_next'", "outputs are")),
        (("obs", "h_in", "actions", "h_out"), False, {"state": {"c_in": "h_out"}}, ("'c_in'", "inputs are")),
    ],
    ids=["symbolic shape", "no paired output", "named output missing", "named input missing"],
)
def test_bad_state_is_refused_by_name(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    names: tuple[str, str, str, str],
    dynamic: bool,
    fields: dict,
    words: tuple[str, ...],
) -> None:
    line = refused(tmp_path, export(tmp_path / "rnn.onnx", names, dynamic_state=dynamic), fields, capsys)
    for word in words:
        assert word in line, f"{word!r} not in: {line}"


def test_evaluation_starts_each_episode_of_a_recurrent_member_from_zeros(tmp_path: Path) -> None:
    policy = imported(tmp_path, export(tmp_path / "lstm.onnx", ("obs", "h_in", "actions", "h_out")))
    env = make_env(FAMILY, seed=0)
    task = FAMILY.get_task("vel_1.500")
    first = run_episodes(policy, env, task, 1, seed=3)
    again = run_episodes(policy, env, task, 1, seed=3)  # the same episode: the same return, state carried or not
    assert again.mean_return == first.mean_return
