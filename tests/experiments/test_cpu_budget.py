"""Equal compute as a real budget (issue 30): an arm trains on CPU seconds of its training process, counted
across a resume; a trial records what it ran on (the CPU's model and matmul flags, torch, threads, dtype: issue
41); a spec with two budgets, or a zero one, is refused by name."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
import torch
import yaml

from pacman_ros.experiments import trial as trial_module
from pacman_ros.experiments.runner import ExperimentError, check_references
from pacman_ros.experiments.spec import SpecError, parse_spec
from pacman_ros.experiments.trial import (
    RESULT_NAME,
    Trial,
    TrialError,
    cpu_budget,
    cpu_description,
    machine_record,
    run_trial,
    trial_dir,
    trials_of,
)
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


XEON_AMX = """processor\t: 0
model name\t: Intel(R) Xeon(R) Platinum 8480+
flags\t\t: fpu sse2 avx avx2 fma avx512f avx512bw avx512_vnni avx512_bf16 avx512_fp16 amx_tile amx_bf16 amx_int8
processor\t: 1
model name\t: Intel(R) Xeon(R) Platinum 8480+
flags\t\t: fpu sse2 avx avx2 fma avx512f avx512bw avx512_vnni avx512_bf16 avx512_fp16 amx_tile amx_bf16 amx_int8
"""
GRAVITON = """processor\t: 0
BogoMIPS\t: 2100.00
Features\t: fp asimd evtstrm aes pmull sha1 sha2 crc32 atomics fphp asimdhp cpuid sve i8mm bf16 sve2
CPU part\t: 0xd4f
"""


def test_the_cpu_flags_that_change_matmul_speed_are_read_from_cpuinfo() -> None:
    model, flags = cpu_description(XEON_AMX)
    assert model == "Intel(R) Xeon(R) Platinum 8480+"  # the first processor's, once
    assert flags == ["amx_bf16", "amx_int8", "amx_tile", "avx2", "avx512_bf16", "avx512_fp16", "avx512_vnni",
                     "avx512f", "fma"]  # fmt: skip
    assert cpu_description(GRAVITON) == (None, ["bf16", "i8mm", "sve", "sve2"])  # ARM: "Features", no model line
    assert cpu_description("") == (None, [])


def test_a_machine_without_cpuinfo_still_records_its_model_and_no_flags(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(trial_module, "CPUINFO", tmp_path / "absent")
    record = machine_record(1)
    assert record["cpu_flags"] == [] and record["cpu_model"] and record["threads"] == 1


def test_a_new_trial_records_the_cpu_its_matmul_flags_torch_threads_and_dtype(tmp_path: Path) -> None:
    """One tiny trial of the smoke spec's single arm (100 env steps, one held-out task, no few-shot stage)."""
    doc = json.loads(json.dumps(SMOKE)) | {"arms": [{"name": "single", "method": "single"}], "steps": 100}
    doc |= {"sac": {"hidden": [16, 16], "batch_size": 16, "learning_starts": 20}, "save_every": 50}
    doc |= {"evaluation": {"episodes": 1, "splits": ["test"], "max_tasks": 1}}
    doc.pop("few_shot")
    result = json.loads(Path(run_trial(parse_spec(doc).to_doc(), "single", 0, str(tmp_path))).read_text())
    machine = result["machine"]
    assert set(machine) == {"cpu_model", "cpu_flags", "cpu_count", "torch", "threads", "niceness", "matmul_dtype"}
    assert machine["matmul_dtype"] == "float32" and machine["threads"] == 1 and machine["niceness"] == os.nice(0)
    assert machine["torch"] == torch.__version__ and machine["cpu_model"]
    assert machine["cpu_flags"] == sorted(set(machine["cpu_flags"]) & trial_module.MATMUL_FLAGS)
    if trial_module.CPUINFO.exists():  # this machine's flags, as /proc/cpuinfo gives them
        assert machine["cpu_flags"] == cpu_description(trial_module.CPUINFO.read_text())[1]
    assert result["env_steps"] == 100 and result["cpu_seconds"] > 0 and result["load_1min"]["samples"] >= 2
