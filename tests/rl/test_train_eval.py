"""pacman-train on a tiny budget writes a committee directory that loads, resumes and that pacman-eval reads."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from pacman_ros.committee.directory import checkpoint_path, sha256_file
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.policy.checkpoint import CheckpointError, read_checkpoint
from pacman_ros.policy.inference import load_policy
from pacman_ros.tools import evaluate as eval_cli
from pacman_ros.tools import train as train_cli

TINY = [
    "--family",
    "halfcheetah_vel",
    "--steps",
    "300",
    "--learning-starts",
    "100",
    "--hidden",
    "32,32",
    "--batch-size",
    "32",  # nothing here is judged on what the members learn: the smallest batch that trains them
    "--threads",
    "1",
    "--no-progress",
]


@pytest.fixture(scope="module")
def committee(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("committee")
    assert train_cli.main([*TINY, "--k", "2", "--epsilon", "0.8", "--out", str(out)]) == 0
    return out


def test_training_writes_a_valid_committee(committee: Path) -> None:
    manifest = load_manifest(committee)  # validates memberships and every checkpoint's sha256
    assert manifest.family == "halfcheetah_vel" and manifest.k == 2 and manifest.coverage == 1.0
    for m in manifest.members:
        path = checkpoint_path(committee, m)
        assert m.sha256 == sha256_file(path)
        policy = load_policy(path, family="halfcheetah_vel", obs_dim=17, act_dim=6, param_dim=1)
        assert policy.meta.steps == 300 and policy.meta.hidden == (32, 32)
        assert policy.act(np.zeros(17), np.array([1.0])).shape == (6,)
        assert (committee / "curves" / f"member_{m.index}.png").stat().st_size > 0
    with open(committee / "training_log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * (300 // 200)  # each member finished one 200-step episode
    for r in rows:  # every member only ever trains on its own cluster's tasks
        assert r["task_id"] in manifest.members[int(r["member"])].tasks


def test_eval_reads_the_committee(committee: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        eval_cli.main(["--committee", str(committee), "--split", "test", "--episodes", "1", "--json", "--no-progress"])
        == 0
    )
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["tasks"]) == 20 and doc["summary"]["tasks"] == 20
    for t in doc["tasks"]:
        assert t["split"] == "test" and len(t["member_returns"]) == 2
        assert t["oracle_score"]["mean_return"] >= t["selected_score"]["mean_return"]
        assert t["oracle_score"]["mean_return"] == max(t["member_returns"])
        assert t["selected_score"]["success_rate"] is None  # halfcheetah_vel has no success signal
        assert -5.0 < t["selected_score"]["mean_velocity"] < 15.0  # m/s forward: the velocity the task commands
    assert doc["summary"]["selector_velocity"] == pytest.approx(
        sum(t["selected_score"]["mean_velocity"] for t in doc["tasks"]) / 20
    )


def test_few_shot_with_finetuning(committee: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from pacman_ros.rl.evaluate import few_shot
    from pacman_ros.rl.sac import SACConfig

    results = few_shot(
        committee,
        shots=1,
        finetune_steps=150,
        episodes=1,
        task_ids=["vel_0.405", "vel_2.668"],
        config=SACConfig(learning_starts=50, threads=1),
    )
    assert [r.task_id for r in results] == ["vel_0.405", "vel_2.668"]
    for r in results:
        assert r.chosen == int(np.argmax(r.trial_returns)) and r.after is not None
    manifest = load_manifest(committee)  # fine-tuning works on a copy: the committee is unchanged
    assert all(read_checkpoint(checkpoint_path(committee, m))[0].steps == 300 for m in manifest.members)


def test_resume_continues_from_the_checkpoints(tmp_path: Path) -> None:
    out = tmp_path / "c"
    assert train_cli.main([*TINY, "--k", "1", "--epsilon", "2", "--out", str(out)]) == 0
    args = [a if a != "300" else "500" for a in TINY]
    assert train_cli.main([*args, "--k", "1", "--epsilon", "2", "--out", str(out), "--json"]) == 0
    manifest = load_manifest(out)
    assert read_checkpoint(checkpoint_path(out, manifest.members[0]))[0].steps == 500


def test_uncovered_tasks_are_reported_not_trained(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "c"
    assert train_cli.main([*TINY, "--k", "2", "--epsilon", "0.2", "--out", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    manifest = load_manifest(out)
    assert summary["uncovered"] == manifest.uncovered and len(manifest.uncovered) > 0
    assert "not covered" in captured.err
    with open(out / "training_log.csv", newline="") as f:
        assert not {r["task_id"] for r in csv.DictReader(f)} & set(manifest.uncovered)


def test_bad_arguments_and_inputs_exit_2(tmp_path: Path, committee: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (
        [*TINY, "--k", "0", "--epsilon", "1", "--out", str(tmp_path / "a")],
        [*TINY, "--k", "2", "--epsilon", "-1", "--out", str(tmp_path / "a")],
        [*TINY[:1], "nope", *TINY[2:], "--k", "2", "--epsilon", "1", "--out", str(tmp_path / "a")],
        [*TINY, "--k", "3", "--epsilon", "0.8", "--out", str(committee)],
    ):  # other settings than stored
        with pytest.raises(SystemExit) as exc:
            train_cli.main(argv)
        assert exc.value.code == 2
    assert "error" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        eval_cli.main(["--committee", str(tmp_path / "missing"), "--no-progress"])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        eval_cli.main(["--committee", str(committee), "--tasks", "vel_9", "--no-progress"])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        eval_cli.main(["--committee", str(committee), "--finetune-steps", "10", "--no-progress"])
    assert exc.value.code == 2


def test_a_committee_whose_member_files_are_gone_is_refused_unchanged(
    committee: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A run directory copied without its ignored weights (a fresh clone) is refused with the way out, not
    half-resumed: its CPU-seconds count and logs would belong to networks that are gone."""
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(committee, copy)
    shutil.rmtree(copy / "members")
    for state in copy.glob("*.resume.safetensors"):
        state.unlink()
    before = {p: p.read_bytes() for p in copy.rglob("*") if p.is_file()}
    with pytest.raises(SystemExit) as exc:
        train_cli.main([*TINY, "--k", "2", "--epsilon", "0.8", "--out", str(copy)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "members/member_0.safetensors" in err and "--force" in err
    assert {p: p.read_bytes() for p in copy.rglob("*") if p.is_file()} == before


def test_eval_refuses_a_corrupted_member(committee: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(committee, copy)
    manifest = load_manifest(copy)
    path = checkpoint_path(copy, manifest.members[1])
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(SystemExit) as exc:
        eval_cli.main(["--committee", str(copy), "--no-progress"])
    assert exc.value.code == 2
    assert "sha256" in capsys.readouterr().err  # the manifest's hash check fires before the file is parsed
    manifest.members[1].sha256 = None
    with pytest.raises(CheckpointError, match="truncated"):
        load_policy(path)


def test_interrupt_saves_and_resumes(tmp_path: Path) -> None:
    from pacman_ros.rl.sac import SACConfig
    from pacman_ros.rl.trainer import train_committee

    def stop(_record) -> None:
        raise KeyboardInterrupt

    cfg = SACConfig(hidden=(32, 32), learning_starts=100, threads=1)
    with pytest.raises(KeyboardInterrupt):
        train_committee("halfcheetah_vel", 1, 2.0, "gia", 400, tmp_path, config=cfg, progress=False, on_episode=stop)
    manifest = load_manifest(tmp_path)
    assert read_checkpoint(checkpoint_path(tmp_path, manifest.members[0]))[0].steps == 200  # first episode's end
    report = train_committee("halfcheetah_vel", 1, 2.0, "gia", 400, tmp_path, config=cfg, progress=False)
    assert report.steps_this_run == 200 and report.steps_per_member == 400


def test_ball_tasks_train_a_member_over_its_whole_ball(tmp_path: Path) -> None:
    """One member on one training task (1.0 m/s, epsilon 0.5) plus 2 tasks spread over its ball: its
    three episodes are the cluster task, then 0.5 and 1.5 m/s, the ball's edges."""
    out = tmp_path / "ball"
    args = [
        "--family",
        "halfcheetah_vel",
        "--steps",
        "600",
        "--learning-starts",
        "1000",
        "--hidden",
        "16,16",
        "--threads",
        "1",
        "--no-progress",
        "--k",
        "1",
        "--epsilon",
        "0.5",
        "--tasks",
        "vel_1.000",
        "--ball-tasks",
        "2",
        "--out",
        str(out),
    ]
    assert train_cli.main(args) == 0
    with open(out / "training_log.csv", newline="") as f:
        assert [r["task_id"] for r in csv.DictReader(f)] == ["vel_1.000", "vel_0.500", "vel_1.500"]
    assert [t.task_id for t in load_manifest(out).tasks] == ["vel_1.000"]  # the manifest describes the cover


def test_ball_tasks_of_a_family_without_a_continuous_task_space_write_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "humanoid"
    with pytest.raises(SystemExit) as exit_info:
        train_cli.main(
            [
                "--family",
                "humanoid_dir",
                "--k",
                "2",
                "--epsilon",
                "0.5",
                "--steps",
                "10",
                "--ball-tasks",
                "2",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
    assert exit_info.value.code == 2
    assert "no continuous task space" in capsys.readouterr().err and not out.exists()
