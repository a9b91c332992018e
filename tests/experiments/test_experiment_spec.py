"""The spec's own rules without Ray: per-arm budgets, the order trials start in, and an older spec.json."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from pacman_ros.committee.directory import RESUME_NAME
from pacman_ros.experiments.runner import ExperimentError, prepare_directory
from pacman_ros.experiments.spec import SpecError, parse_spec
from pacman_ros.experiments.trial import ATTEMPTS_NAME, running_progress, trial_dir, trials_of
from pacman_ros.rl.resume import read_resume, read_resume_doc
from pacman_ros.rl.sac import SACConfig
from pacman_ros.rl.trainer import train_committee

REPO = Path(__file__).parents[2]
SMOKE = yaml.safe_load((REPO / "experiments" / "smoke.yaml").read_text())


def _spec(**arm0: object) -> dict:
    doc = json.loads(json.dumps(SMOKE))
    doc["arms"][0].update(arm0)
    return doc


def test_an_arm_may_train_on_a_budget_of_its_own() -> None:
    spec = parse_spec(_spec(steps=3 * SMOKE["steps"]))
    own, other = spec.arms
    assert spec.trial_steps(own) == 3 * SMOKE["steps"] and spec.member_steps(own) == 3 * SMOKE["steps"] // own.k
    assert spec.trial_steps(other) == SMOKE["steps"]


@pytest.mark.parametrize("steps", [0, -5, "many"])
def test_a_bad_arm_budget_names_its_field(steps: object) -> None:
    with pytest.raises(SpecError, match=r"arms\[0\]\.steps"):
        parse_spec(_spec(steps=steps))


def test_trials_start_seed_by_seed() -> None:
    spec = parse_spec(SMOKE)
    names = [t.name for t in trials_of(spec)]
    per_seed = len(spec.arms) + (1 if spec.few_shot is not None and spec.few_shot.scratch else 0)
    for i, seed in enumerate(spec.seeds):
        assert all(n.endswith(f"-seed{seed}") for n in names[i * per_seed : (i + 1) * per_seed]), names


def test_a_spec_json_from_before_arm_budgets_still_matches_its_yaml(tmp_path: Path) -> None:
    spec = parse_spec(SMOKE)
    prepare_directory(spec, tmp_path)
    held = json.loads((tmp_path / "spec.json").read_text())
    for arm in held["arms"]:
        del arm["steps"]  # as an earlier version wrote it
    (tmp_path / "spec.json").write_text(json.dumps(held))
    prepare_directory(spec, tmp_path)  # the same spec: accepted
    with pytest.raises(ExperimentError, match="arms"):
        prepare_directory(parse_spec(_spec(steps=2 * SMOKE["steps"])), tmp_path)


def test_a_spec_may_add_arms_and_seeds_but_not_change_them(tmp_path: Path) -> None:
    prepare_directory(parse_spec(SMOKE), tmp_path)
    more = json.loads(json.dumps(SMOKE))
    more["seeds"] = [*SMOKE["seeds"], 99]
    more["arms"].append({"name": "pacman_wall", "method": "gia", "k": 2, "epsilon": 0.8, "steps": 2 * SMOKE["steps"]})
    prepare_directory(parse_spec(more), tmp_path)  # extends the experiment: recorded
    assert json.loads((tmp_path / "spec.json").read_text())["seeds"][-1] == 99
    for change in ({"seeds": SMOKE["seeds"][:1]}, {"steps": 2 * SMOKE["steps"]}):
        with pytest.raises(ExperimentError, match="another spec"):
            prepare_directory(parse_spec(more | change), tmp_path)


def test_report_only_aggregates_the_finished_trials_and_names_the_rest(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`pacman-experiment SPEC --out DIR --report` starts no Ray and trains nothing: with no trial finished
    yet it writes a report that names every trial as missing."""
    from pacman_ros.tools import experiment as experiment_cli

    spec = parse_spec(SMOKE)
    prepare_directory(spec, tmp_path)
    smoke = str(REPO / "experiments" / "smoke.yaml")
    assert experiment_cli.main([smoke, "--out", str(tmp_path), "--report", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["trials"] == 0 and summary["missing"] == [t.name for t in trials_of(spec)]
    assert "Not finished yet (6)" in (tmp_path / "results.md").read_text()
    assert not (tmp_path / "trials").exists()


def test_the_progress_bar_shows_running_trials_member_steps_from_their_last_save(tmp_path: Path) -> None:
    """What pacman-experiment's bar shows between trials: started in this run, not finished, read from the
    resume file's header alone (the same document read_resume parses)."""
    spec = parse_spec(SMOKE)
    pacman, single = trials_of(spec)[:2]
    directory = trial_dir(tmp_path, pacman)
    config = SACConfig(hidden=(32, 32), batch_size=32, learning_starts=50, threads=1)
    train_committee("halfcheetah_vel", 2, 0.8, "gia", 100, directory, config=config, progress=False, save_every=50)
    assert read_resume_doc(directory / RESUME_NAME) == read_resume(directory / RESUME_NAME)[0]
    (directory / ATTEMPTS_NAME).write_text(json.dumps({"pid": 1, "start_step": 0, "time": 1000.0}) + "\n")
    trial_dir(tmp_path, single).mkdir(parents=True)  # started, not saved yet
    (trial_dir(tmp_path, single) / ATTEMPTS_NAME).write_text(json.dumps({"pid": 2, "start_step": 0, "time": 1000.0}))
    assert running_progress(spec, tmp_path, [pacman, single], since=999.0) == "pacman-seed0 100/200, single-seed0 0/400"
    assert running_progress(spec, tmp_path, [pacman, single], since=1001.0) == ""  # an earlier run's attempts
