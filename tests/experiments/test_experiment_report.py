"""The experiment report of a family with a success signal (Meta-World): success rates keep three decimals in
results.md, and each split gets a per-task success plot. Trials are built from real evaluation records."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

import pytest

from pacman_ros.experiments.report import write_report
from pacman_ros.experiments.spec import load_spec
from pacman_ros.rl.evaluate import Score, TaskEvaluation, summarize

REPO = Path(__file__).resolve().parents[2]
SPEC = REPO / "experiments" / "metaworld_mt50_one_core.yaml"


def _trial(arm: str, seed: int, successes: list[float]) -> dict[str, Any]:
    rows = [
        TaskEvaluation(
            task_id=f"task-{i}",
            split=split,
            covered=True,
            distance=0.1,
            selected=0,
            selected_score=Score(mean_return=100.0 * s, success_rate=s, episodes=3),
            oracle=0,
            oracle_score=Score(mean_return=100.0 * s, success_rate=s, episodes=3),
            member_returns=[100.0 * s],
        )
        for split in ("train", "test")
        for i, s in enumerate(successes)
    ]
    zero_shot = {
        split: {
            "summary": summarize([r for r in rows if r.split == split]),
            "tasks": [asdict(r) for r in rows if r.split == split],
        }
        for split in ("train", "test")
    }
    return {"arm": arm, "seed": seed, "k": 3, "curve": [[100, 1.0], [200, 2.0]], "zero_shot": zero_shot,
            "few_shot": {}}  # fmt: skip


def test_success_rates_keep_their_decimals_and_get_a_plot(tmp_path: Path) -> None:
    spec = load_spec(SPEC)
    results = [
        _trial("pacman", 0, [1.0, 0.0, 1 / 3]),  # mean 0.444
        _trial("pacman", 1, [1.0, 0.0, 0.0]),  # mean 0.333
        _trial("single", 0, [0.0, 0.0, 1 / 3]),
    ]
    written = write_report(spec, tmp_path, results, missing=["kmeans-seed0"])
    table = (tmp_path / "results.md").read_text()
    # columns test.oracle_return, then test.oracle_success: returns keep one decimal, success rates three
    assert "| pacman | 38.9 ± 70.6 (n=2) | 0.389 ± 0.706 (n=2) |" in table
    assert "0.111 (n=1)" in table and "kmeans-seed0" in table
    for split in ("train", "test"):
        assert tmp_path / f"success_{split}.png" in written
        assert (tmp_path / f"success_{split}.png").stat().st_size > 0
    assert not (tmp_path / "velocity_test.png").exists()  # Meta-World commands no velocity
    assert "| pacman-seed1 | train success_rate 0.333 ± 1.434 (n=3); test success_rate" in table  # CI over tasks


def test_each_trial_shows_its_training_time_and_where_it_resumed(tmp_path: Path) -> None:
    spec = load_spec(SPEC)
    straight = _trial("pacman", 0, [1.0]) | {"train_seconds_this_attempt": 3135.9, "attempts": [{"start_step": 0}]}
    resumed = _trial("single", 0, [0.0]) | {
        "train_seconds_this_attempt": 1200.2,
        "attempts": [{"start_step": 0}, {"start_step": 50_000}],
    }
    write_report(spec, tmp_path, [straight, resumed])
    table = (tmp_path / "results.md").read_text()
    assert "| trial | zero-shot | env steps | CPU s | matmul | CPU | load | training time |" in table
    assert "(n=1) | - | - | - | - | - | 3,136 s |" in table  # a trial from before the compute records
    assert "(n=1) | - | - | - | - | - | 1,200 s (resumed at member step 50,000) |" in table
    recorded = straight | {"env_steps": 300_000, "cpu_seconds": 2875.4, "load_1min": {"min": 1.0, "mean": 1.5,
                           "max": 2.25, "samples": 9}, "machine": {"matmul_dtype": "float32", "threads": 1,
                           "cpu_model": "AMD EPYC"}}  # fmt: skip
    write_report(spec, tmp_path, [recorded])
    table = (tmp_path / "results.md").read_text()
    assert "| 300,000 | 2,875 | float32, 1 thread(s) | AMD EPYC | 1.0-2.2 (mean 1.5) | 3,136 s |" in table
    flagged = recorded | {"machine": recorded["machine"] | {"cpu_flags": ["avx2", "avx512_bf16", "avx512f", "fma"]}}
    bare = recorded | {"machine": recorded["machine"] | {"cpu_flags": []}}
    write_report(spec, tmp_path, [flagged, bare | {"arm": "single"}])
    table = (tmp_path / "results.md").read_text()
    assert "| float32, 1 thread(s) | AMD EPYC (avx2, avx512_bf16, avx512f, fma) | 1.0-2.2" in table
    assert "| float32, 1 thread(s) | AMD EPYC (none) | 1.0-2.2" in table  # recorded: none of the matmul flags


def test_arms_are_compared_with_the_seed_as_the_unit(tmp_path: Path) -> None:
    """Per seed the task means differ by +0.5 and +0.1 (pacman minus single): mean 0.3 ± t(0.975, 1) * 0.2828 /
    sqrt(2) = 0.3 ± 2.541, which holds 0; the pooled task-seed pairs are only described."""
    spec = load_spec(SPEC)
    results = [
        _trial("pacman", 0, [1.0, 0.5]),
        _trial("single", 0, [0.5, 0.0]),
        _trial("pacman", 1, [0.6, 0.6]),
        _trial("single", 1, [0.5, 0.5]),
    ]
    write_report(spec, tmp_path, results)
    text = (tmp_path / "results.md").read_text()
    row = "| pacman | single | test success_rate | [0, 1] | +0.500, +0.100 | 0.300 ± 2.541 (n=2) |"
    assert row + " no difference detected at 2 seeds | 0.94 " in text
    doc = json.loads((tmp_path / "results.json").read_text())
    (cmp,) = [c for c in doc["comparisons"] if (c["arm"], c["split"]) == ("pacman", "test")]
    assert cmp["differences"] == pytest.approx([0.5, 0.1]) and cmp["seeds"] == [0, 1]
    # task 0: pacman's 1.0 and 0.6 beat single's 0.5 and 0.5 in all 4 seed pairs; task 1: 0.5 and 0.6 against
    # 0.0 and 0.5 in 3 pairs and a tie (half): (1 + 3.5 / 4) / 2
    assert cmp["probability_of_improvement"]["p"] == pytest.approx(0.9375)
    (iqm,) = [r for r in doc["iqm"] if (r["arm"], r["split"]) == ("single", "test")]
    assert iqm["iqm"] == pytest.approx(0.5) and iqm["low"] <= 0.5 <= iqm["high"]  # middle half of 0, .5, .5, .5
    assert "a description, not a test" in text
    assert doc["training_pick"] == {"trial": "pacman-seed0", "metric": "success_rate", "train": 0.75, "test": 0.75}
    assert "picked on the training targets alone: pacman-seed0" in text


def test_each_arm_is_set_against_the_single_policy_and_kmeans_task_by_task(tmp_path: Path) -> None:
    """Only seeds both arms finished are paired: pacman's seed 1 has no single trial beside it, kmeans's seed 1
    none either; pacman meets kmeans (same K, epsilon and budget) at seed 1 only."""
    spec = load_spec(SPEC)
    results = [
        _trial("pacman", 0, [1.0, 0.0, 1 / 3]),
        _trial("pacman", 1, [1.0, 1.0, 1.0]),
        _trial("single", 0, [0.0, 0.0, 1 / 3]),
        _trial("kmeans", 1, [0.0, 0.0, 1.0]),
    ]
    write_report(spec, tmp_path, results)
    table = (tmp_path / "results.md").read_text().split("Task by task")[1].split("Per trial")[0]
    # differences per task at seed 0: +1, 0, 0 -> mean 0.333, ahead on 1 of 3
    assert "| pacman | single | train success_rate | [0] | 0.333 ± 1.434 (n=3) | 1 of 3 |" in table
    assert "| pacman | single | test success_rate | [0] |" in table
    # against kmeans at seed 1: +1, +1, 0 -> mean 0.667, ahead on 2 of 3
    assert "| pacman | kmeans | train success_rate | [1] | 0.667 ± 1.434 (n=3) | 2 of 3 |" in table
    assert "| kmeans | single |" not in table  # no seed both finished


def test_a_retired_arms_trial_is_listed_and_weighed_by_the_pick_but_compared_with_nothing(tmp_path: Path) -> None:
    """A trial directory of an arm the spec no longer has (runner.retired_trials) stays in the report: a
    committee shipped from it must stay traceable. It is the best on the training targets here, so it is the
    pick; no comparison or summary row holds its arm."""
    from pacman_ros.experiments.runner import retired_trials
    from pacman_ros.experiments.trial import RESULT_NAME, TRIALS_DIR

    spec = load_spec(SPEC)
    retired = _trial("pacman_wall", 0, [1.0, 1.0])
    (tmp_path / TRIALS_DIR / "pacman_wall-seed0").mkdir(parents=True)
    (tmp_path / TRIALS_DIR / "pacman_wall-seed0" / RESULT_NAME).write_text(json.dumps(retired))
    (tmp_path / TRIALS_DIR / "pacman-seed0").mkdir()
    (tmp_path / TRIALS_DIR / "pacman-seed0" / RESULT_NAME).write_text(json.dumps(_trial("pacman", 0, [0.5, 0.5])))
    assert [r["arm"] for r in retired_trials(spec, tmp_path)] == ["pacman_wall"]  # pacman is the spec's own
    results = [_trial("pacman", 0, [0.5, 0.5]), _trial("single", 0, [0.5, 0.0])]
    write_report(spec, tmp_path, results, retired=retired_trials(spec, tmp_path))
    text = (tmp_path / "results.md").read_text()
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["training_pick"]["trial"] == "pacman_wall-seed0" and doc["retired"] == ["pacman_wall-seed0"]
    assert "| pacman_wall-seed0 (retired arm) |" in text
    assert "pacman_wall" not in doc["summary"] and all(
        "pacman_wall" not in (c["arm"], c["against"]) for c in doc["comparisons"]
    )
