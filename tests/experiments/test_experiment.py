"""pacman-experiment end to end on a local Ray with 2 CPUs: experiments/smoke.yaml runs, a trial whose worker
is SIGKILLed mid-training is retried and resumed (not restarted), a rerun skips every finished trial; a bad
spec exits 2 naming the field, and a Ray address nobody answers on fails within 30 s."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from pacman_ros.experiments.spec import load_spec
from pacman_ros.experiments.trial import ATTEMPTS_NAME, TRIALS_DIR, read_attempts
from pacman_ros.tools import experiment as experiment_cli
from tests.experiments.smoke_run import REPO, SMOKE, VICTIM, experiment_command, experiment_env, saved_mid_run


# The suite's longest test (six trials on Ray, one killed and resumed): 30 s alone, 164 s in the 4-worker suite on 2
# cores (449 s while Ray's trials ran at nice 15). Its hang guard is set to match; it asserts no duration.
@pytest.mark.timeout(900)
def test_smoke_experiment_survives_a_killed_worker_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "smoke"
    run = subprocess.Popen(
        experiment_command(out), env=experiment_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    victim = out / TRIALS_DIR / VICTIM
    killed = None
    while run.poll() is None and killed is None:
        if (victim / ATTEMPTS_NAME).exists() and saved_mid_run(victim, final=200):
            killed = read_attempts(victim)[0]["pid"]
            os.kill(killed, signal.SIGKILL)
        time.sleep(0.02)
    stdout, stderr = run.communicate(timeout=600)  # generous: a loaded 2-core machine takes minutes
    assert run.returncode == 0, stderr
    assert killed is not None, "the victim trial finished before it could be killed"

    attempts = read_attempts(victim)
    assert [a["pid"] for a in attempts][0] == killed and len(attempts) == 2
    assert attempts[1]["start_step"] > 0  # resumed from its last save, not restarted
    log = (victim / "training_log.csv").read_text().splitlines()
    assert len(log) == 1 + 2  # header + one 200-step episode per member: nothing logged twice
    doc = json.loads((out / "results.json").read_text())
    assert len(doc["trials"]) == 6  # 2 arms x 2 seeds + the scratch baseline per seed
    by_name = {f"{t['arm']}-seed{t['seed']}": t for t in doc["trials"]}
    assert by_name[VICTIM]["steps_per_member"] == 200 and len(by_name[VICTIM]["attempts"]) == 2
    for trial in doc["trials"]:
        if trial["arm"] != "scratch":
            assert len(trial["zero_shot"]["test"]["tasks"]) == 3 and trial["few_shot"]["60"]
    # Ray starts its workers at nice 15; a local Ray's trials run at the driver's priority (runner.ray_environment)
    assert {t["machine"]["niceness"] for t in doc["trials"] if t["arm"] != "scratch"} == {os.nice(0)}
    assert set(doc["summary"]) == {"pacman", "single", "scratch"}
    assert doc["summary"]["pacman"]["test.selector_return"]["n"] == 2
    for name in (
        "results.md",
        "learning_curves.png",
        "per_task_train.png",
        "per_task_test.png",
        "velocity_test.png",
        "few_shot.png",
    ):
        assert (out / name).stat().st_size > 0
    assert "± " in (out / "results.md").read_text()

    again = subprocess.run(experiment_command(out), env=experiment_env(), capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert "every trial has finished: the report only" in again.stderr  # and no Ray started for it
    for trial in (out / TRIALS_DIR).iterdir():  # every trial was finished: none started again
        assert len(read_attempts(trial)) == (2 if trial.name == VICTIM else 1)
    _compare_with_a_baseline(out, tmp_path)


def _compare_with_a_baseline(baseline: Path, tmp_path: Path) -> None:
    """--baseline pairs trials by arm and seed and names the learner change; a baseline that measures something
    else (another evaluation) exits 2 and writes nothing. The finished smoke run stands in for both sides."""
    doc = yaml.safe_load(SMOKE.read_text())
    doc["sac"]["batch_size"] = 16
    changed, out = tmp_path / "changed.yaml", tmp_path / "changed"
    changed.write_text(yaml.safe_dump(doc))
    shutil.copytree(baseline, out)
    (out / "spec.json").write_text(json.dumps(load_spec(changed).to_doc()))
    args = [str(changed), "--out", str(out), "--report", "--json", "--baseline", str(baseline)]
    assert experiment_cli.main(args) == 0
    report = (out / "baseline.md").read_text()
    assert "batch_size 16 (baseline 32)" in report and "| pacman | 1 | test.selector_return |" in report
    assert "| pacman | test.selector_return | 2 | +0.0 |" in report and "left out" not in report
    assert (out / "baseline_curves.png").stat().st_size > 0

    doc["evaluation"]["episodes"] = 2
    other, elsewhere = tmp_path / "other.yaml", tmp_path / "other"
    other.write_text(yaml.safe_dump(doc))
    shutil.copytree(baseline, elsewhere)
    (elsewhere / "spec.json").write_text(json.dumps(load_spec(other).to_doc()))
    with pytest.raises(SystemExit) as exc:
        experiment_cli.main([str(other), "--out", str(elsewhere), "--report", "--baseline", str(baseline)])
    assert exc.value.code == 2 and not (elsewhere / "baseline.md").exists()


def _bad_spec(tmp_path: Path, **change: object) -> Path:
    doc = yaml.safe_load(SMOKE.read_text())
    for key, value in change.items():
        if key == "arm0":
            doc["arms"][0].update(value)
        else:
            doc[key] = value
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"arm0": {"k": 0}}, "arms[0].k"),
        ({"arm0": {"method": "magic"}}, "arms[0].method"),
        ({"family": "nope"}, "family"),
        ({"seeds": []}, "seeds"),
        ({"steps": "many"}, "steps"),
        ({"evalution": {}}, "evalution"),
    ],
)
def test_a_bad_spec_exits_2_naming_the_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], change: dict, field: str
) -> None:
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        experiment_cli.main([str(_bad_spec(tmp_path, **change)), "--out", str(out), "--no-progress"])
    assert exc.value.code == 2
    assert f"field '{field}'" in capsys.readouterr().err
    assert not out.exists()


def test_trials_refuses_unknown_names_before_it_starts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "some"
    with pytest.raises(SystemExit) as exc:
        experiment_cli.main([str(SMOKE), "--out", str(out), "--trials", "single-seed1", "pacman-seed7"])
    assert exc.value.code == 2 and "pacman-seed7" in capsys.readouterr().err and not out.exists()


def test_an_address_nobody_answers_on_fails_clearly(tmp_path: Path) -> None:
    out = tmp_path / "out"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pacman_ros.tools.experiment",
            str(SMOKE),
            "--out",
            str(out),
            "--address",
            "127.0.0.1:1",
            "--no-progress",
        ],  # fmt: skip
        env=experiment_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and "no Ray cluster answers at 127.0.0.1:1" in done.stderr
    assert not out.exists()


@pytest.mark.parametrize("path", sorted((REPO / "experiments").glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_specs_are_valid(path: Path) -> None:
    spec = load_spec(path)
    if len(spec.arms) > 1:  # a comparison has the single policy and seeds to compare; one arm measures one committee
        assert {a.method for a in spec.arms} >= {"single"} and len(spec.seeds) >= 2
