"""Equal compute as a real budget (issue 30): an arm trains on CPU seconds of its training process, counted
across a resume; a trial records what it ran on; a spec with two budgets, or a zero one, is refused by name."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from pacman_ros.experiments.runner import ExperimentError, check_references
from pacman_ros.experiments.spec import SpecError, parse_spec
from pacman_ros.experiments.trial import RESULT_NAME, Trial, TrialError, cpu_budget, trial_dir, trials_of
from pacman_ros.rl.cpu_clock import CPU_NAME, read_cpu_seconds
from pacman_ros.rl.sac import SACConfig
from pacman_ros.rl.trainer import train_committee

REPO = Path(__file__).parents[2]
SMOKE = yaml.safe_load((REPO / "experiments" / "smoke.yaml").read_text())
TINY = SACConfig(hidden=(16, 16), batch_size=16, learning_starts=20, threads=1)


def _with_arm(**arm: object) -> dict:
    doc = json.loads(json.dumps(SMOKE))
    doc["arms"].append({"name": "pacman_cpu", "method": "gia", "k": 2, "epsilon": 0.8} | arm)
    return doc


@pytest.mark.parametrize(
    ("arm", "field"),
    [
        ({"steps": 800, "cpu_seconds": 10}, r"arms\[2\]\.cpu_seconds'"),
        ({"steps": 800, "cpu_seconds_of": "single"}, r"arms\[2\]\.cpu_seconds_of"),
        ({"cpu_seconds": 10, "cpu_seconds_of": "single"}, r"arms\[2\]\.cpu_seconds_of"),
        ({"cpu_seconds": 0}, r"arms\[2\]\.cpu_seconds'"),
        ({"cpu_seconds": -1.5}, r"arms\[2\]\.cpu_seconds'"),
        ({"cpu_seconds": "lots"}, r"arms\[2\]\.cpu_seconds'"),
        ({"steps": 0}, r"arms\[2\]\.steps"),
        ({"cpu_seconds_of": "nobody"}, r"arms\[2\]\.cpu_seconds_of"),
        ({"cpu_seconds_of": "pacman_cpu"}, r"arms\[2\]\.cpu_seconds_of"),  # itself: not an earlier arm
    ],
)
def test_two_budgets_or_a_zero_one_are_refused_by_name(arm: dict, field: str) -> None:
    with pytest.raises(SpecError, match=field):
        parse_spec(_with_arm(**arm))


def test_an_arm_on_another_arms_cpu_seconds_is_refused_before_it_has_them(tmp_path: Path) -> None:
    spec = parse_spec(_with_arm(cpu_seconds_of="single"))
    (arm,) = [a for a in spec.arms if a.cpu_budget]
    assert spec.member_steps(arm) == spec.steps  # each member at most what the K=1 policy takes in all
    with pytest.raises(ExperimentError, match="single-seed0"):
        check_references(spec, tmp_path, [Trial("pacman_cpu", 0)])
    check_references(spec, tmp_path, [Trial("single", 0), Trial("pacman_cpu", 0)])  # run together: accepted
    with pytest.raises(TrialError, match="run single-seed0 first"):
        cpu_budget(spec, arm, 0, tmp_path)
    result = trial_dir(tmp_path, Trial("single", 0)) / RESULT_NAME
    result.parent.mkdir(parents=True)
    result.write_text(json.dumps({"cpu_seconds": 12.5, "attempts": [{"start_step": 0}]}))
    assert cpu_budget(spec, arm, 0, tmp_path) == (12.5, "the CPU seconds single-seed0 trained for")
    assert [t.name for t in trials_of(spec)][:3] == ["pacman-seed0", "single-seed0", "pacman_cpu-seed0"]


def test_training_stops_at_its_cpu_budget_and_a_resume_counts_on(tmp_path: Path) -> None:
    cap = 1_000_000  # steps per member: far more than the budget buys
    first = train_committee("halfcheetah_vel", 1, 2.0, "gia", cap, tmp_path, config=TINY, progress=False,
                            cpu_seconds=0.5, save_every=50, task_ids=["vel_0.500"])  # fmt: skip
    assert first.cpu_seconds >= 0.5 and 0 < first.steps_per_member < cap
    assert read_cpu_seconds(tmp_path) == pytest.approx(first.cpu_seconds, abs=0.01)
    assert json.loads((tmp_path / CPU_NAME).read_text())["steps"] == first.steps_per_member
    assert first.matmul_dtype == "float32" and first.threads == 1  # the default dtype on every machine
    more = train_committee("halfcheetah_vel", 1, 2.0, "gia", cap, tmp_path, config=TINY, progress=False,
                           cpu_seconds=first.cpu_seconds + 0.5, save_every=50, task_ids=["vel_0.500"])  # fmt: skip
    assert more.steps_per_member > first.steps_per_member  # resumed and trained on
    assert more.cpu_seconds >= first.cpu_seconds + 0.5 and more.steps_this_run < cap
