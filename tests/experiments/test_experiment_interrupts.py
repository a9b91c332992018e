"""pacman-experiment interrupted: Ctrl-C stops the running trials after they save, and a trial that raises is
named with its error, its traceback kept, and cleared by the next start (which --trials limits to one trial).
In a file of its own so that pytest -n runs it beside test_experiment.py."""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import yaml

from harness.graph import wait_until
from pacman_ros.committee.directory import RESUME_NAME
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.experiments.trial import ERROR_NAME, TRIALS_DIR
from pacman_ros.rl.resume import read_resume
from tests.experiments.smoke_run import SMOKE, VICTIM, experiment_command, experiment_env, saved_mid_run
from tests.support.processes import descendants


def test_ctrl_c_stops_the_trials_after_they_save(tmp_path: Path) -> None:
    """SIGINT to pacman-experiment: it cancels the running trials, each saves before it ends, and it exits 130
    saying a rerun resumes them, with no Ray process left behind."""
    long = tmp_path / "long.yaml"  # trials far longer than the test: Ctrl-C must not wait for one to end
    long.write_text(yaml.safe_dump(yaml.safe_load(SMOKE.read_text()) | {"steps": 40_000}))
    out = tmp_path / "smoke"
    command = [*experiment_command(out)]
    command[command.index(str(SMOKE))] = str(long)
    run = subprocess.Popen(command, env=experiment_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    trial = out / TRIALS_DIR / VICTIM
    try:
        while run.poll() is None and not saved_mid_run(trial, final=20_000):
            time.sleep(0.02)
        assert run.poll() is None, "the experiment ended before the first trial saved"
        ray_processes = descendants(run.pid)
        assert ray_processes, "the local Ray runs as children of pacman-experiment"
        run.send_signal(signal.SIGINT)
        _, stderr = run.communicate(timeout=300)  # a trial that ran to its end would take far longer
    finally:
        run.kill()
    assert run.returncode == 130, stderr[-3000:]
    assert "the same command resumes them" in stderr
    steps = min(read_resume(trial / RESUME_NAME)[0]["steps"])
    assert 0 < steps < 20_000 and all(m.checkpoint for m in load_manifest(trial).members)
    assert not (trial / "result.json").exists()
    # Ray's daemons end on their own once the driver is gone: wait for that, generously on a loaded machine.
    wait_until(lambda: not [p for p in ray_processes if Path(f"/proc/{p}").exists()], 60, "Ray's processes to exit")


def run_one_trial(out: Path) -> subprocess.CompletedProcess[str]:
    command = [*experiment_command(out), "--trials", "single-seed1"]
    return subprocess.run(command, env=experiment_env(), capture_output=True, text=True, timeout=600)


def test_a_failed_trial_is_named_with_its_error_and_its_traceback_is_kept(tmp_path: Path) -> None:
    """A trial that raises gives one line (the exception, not the last line of Ray's wrapper: a YAML error's
    last line is a caret) and leaves its traceback in error.log, which the next start clears. The rerun, with
    --trials, runs that trial only."""
    out = tmp_path / "failing"
    trial = out / TRIALS_DIR / "single-seed1"
    trial.mkdir(parents=True)
    (trial / "committee.yaml").write_text("members: [\n")  # a committee file cut off mid-write
    done = run_one_trial(out)
    assert done.returncode == 1
    summary = next(line for line in done.stderr.splitlines() if line.strip().startswith("single-seed1:"))
    assert "Error" in summary.split(":")[1] and f"(traceback: {trial / ERROR_NAME})" in summary
    assert "Traceback (most recent call last)" in (trial / ERROR_NAME).read_text()

    (trial / "committee.yaml").unlink()
    again = run_one_trial(out)
    assert again.returncode == 0, again.stderr
    assert not (trial / ERROR_NAME).exists()
    assert [d.name for d in (out / TRIALS_DIR).iterdir()] == ["single-seed1"]
    doc = json.loads((out / "results.json").read_text())
    assert [f"{t['arm']}-seed{t['seed']}" for t in doc["trials"]] == ["single-seed1"]
    assert "pacman-seed0" in doc["missing"]
