"""pacman-cluster end to end: files in, manifest + plot out, JSON and table output, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pacman_ros.committee.manifest import load_manifest
from pacman_ros.tools.cluster import main


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exit_:
        code = int(exit_.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_phi3_gradient_json_and_manifest(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], embeddings_path: Path
) -> None:
    code, out, _ = run(
        capsys,
        "--tasks",
        str(embeddings_path),
        "--k",
        "3",
        "--epsilon",
        "0.8",
        "--method",
        "gradient",
        "--out",
        str(tmp_path / "c"),
        "--json",
    )
    assert code == 0
    s = json.loads(out)
    assert s["coverage"] == 1.0 and len(s["covered"]) == 30 and s["uncovered"] == []
    assert len(s["clusters"]) == 3 and len(s["representatives"][0]) == 3072
    assert s["baseline"]["method"] == "kmeans" and s["baseline"]["coverage"] < 1.0
    assert "drawer-open-v3" not in s["covered"]  # a test task: only the training split was clustered
    m = load_manifest(tmp_path / "c")
    assert m.k == 3 and m.coverage == 1.0 and {t.split for t in m.tasks} == {"train"}
    assert (tmp_path / "c" / "cover.png").stat().st_size > 1000


def test_table_output_for_a_1d_file_with_names_and_splits(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    file = tmp_path / "vel.npz"
    vel = np.linspace(0.0, 3.0, 12)
    np.savez(file, params=vel, names=np.array([f"vel_{v:.3f}" for v in vel]), split=np.array(["train", "test"] * 6))
    code, out, _ = run(
        capsys, "--tasks", str(file), "--k", "2", "--epsilon", "0.5", "--split", "all", "--out", str(tmp_path / "c")
    )
    assert code == 0
    assert "coverage" in out and "KMeans++ baseline" in out and "vel_0.000" in out
    m = load_manifest(tmp_path / "c")
    assert len(m.tasks) == 12 and {t.split for t in m.tasks} == {"train", "test"}
    assert m.family == "vel"  # no 'family' array: the file's stem


def test_smallest_k_and_smallest_epsilon_from_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    file = tmp_path / "p.npz"
    np.savez(file, params=np.array([[0.0], [1.0], [2.0], [3.0]]))
    code, out, _ = run(capsys, "--tasks", str(file), "--k", "2", "--json")
    assert code == 0 and json.loads(out)["epsilon"] == pytest.approx(0.5)
    code, out, _ = run(capsys, "--tasks", str(file), "--epsilon", "0.6", "--json")
    assert code == 0 and json.loads(out)["k"] == 2


def test_2d_plot_is_written(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    file = tmp_path / "p.npz"
    np.savez(file, params=np.random.default_rng(0).uniform(0, 1, (30, 2)))
    code, _, _ = run(
        capsys, "--tasks", str(file), "--k", "3", "--epsilon", "0.2", "--norm", "linf", "--out", str(tmp_path / "c")
    )
    assert code == 0 and (tmp_path / "c" / "cover.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_trained_committee_is_not_overwritten_without_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = tmp_path / "p.npz"
    np.savez(file, params=np.linspace(0, 1, 5))
    out_dir = tmp_path / "c"
    assert run(capsys, "--tasks", str(file), "--k", "2", "--epsilon", "0.3", "--out", str(out_dir))[0] == 0
    text = (
        (out_dir / "committee.yaml")
        .read_text()
        .replace("  tasks:", "  checkpoint: members/member_0.safetensors\n  tasks:", 1)
    )
    (out_dir / "committee.yaml").write_text(text)
    before = (out_dir / "committee.yaml").read_text()
    code, _, err = run(capsys, "--tasks", str(file), "--k", "2", "--epsilon", "0.3", "--out", str(out_dir))
    assert code == 2 and "--force" in err and (out_dir / "committee.yaml").read_text() == before
    assert run(capsys, "--tasks", str(file), "--k", "2", "--epsilon", "0.3", "--out", str(out_dir), "--force")[0] == 0


@pytest.mark.parametrize(
    ("make", "argv", "message"),
    [
        (None, [], "give --k, --epsilon or both"),
        (None, ["--k", "0", "--epsilon", "1"], "integer >= 1"),
        (None, ["--k", "2", "--epsilon", "-1"], "number > 0"),
        (None, ["--k", "50", "--epsilon", "1"], "k must be"),
        ("nothing", ["--k", "2", "--epsilon", "1"], "'params' or 'embeddings'"),
        ("pickle", ["--k", "2", "--epsilon", "1"], "without pickles"),
        ("names", ["--k", "2", "--epsilon", "1"], "one entry per row"),
        ("split", ["--k", "2", "--epsilon", "1"], "'train' or 'test'"),
        ("3072", ["--k", "2", "--epsilon", "1"], "gradient"),
    ],
)
def test_bad_input_exits_2_with_a_message(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], make: str | None, argv: list[str], message: str
) -> None:
    file = tmp_path / "t.npz"
    params = np.random.default_rng(0).uniform(0, 1, (6, 2))
    if make is None:
        np.savez(file, params=params)
    elif make == "nothing":
        np.savez(file, other=params)
    elif make == "pickle":
        np.savez(file, params=np.array([{"a": 1}], dtype=object))
    elif make == "names":
        np.savez(file, params=params, names=np.array(["a", "b"]))
    elif make == "split":
        np.savez(file, params=params, split=np.array(["train", "dev"] * 3))
    elif make == "3072":
        np.savez(file, embeddings=np.random.default_rng(0).normal(size=(6, 3072)))
    code, out, err = run(capsys, "--tasks", str(file), *argv)
    assert code == 2 and message in err and "Traceback" not in err and out == ""


def test_missing_file_and_unknown_family(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run(capsys, "--tasks", str(tmp_path / "absent.npz"), "--k", "1", "--epsilon", "1")
    assert code == 2 and "absent.npz" in err
    code, _, err = run(capsys, "--family", "no_such_family", "--k", "1", "--epsilon", "1")
    assert code == 2 and "no_such_family" in err and "halfcheetah_vel" in err


def test_family_halfcheetah_vel(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(
        capsys, "--family", "halfcheetah_vel", "--k", "3", "--epsilon", "0.5", "--json", "--out", str(tmp_path)
    )
    assert code == 0
    s = json.loads(out)
    assert s["family"] == "halfcheetah_vel" and s["coverage"] >= s["baseline"]["coverage"]
    m = load_manifest(tmp_path)
    assert m.family == "halfcheetah_vel" and all(t.task_id in {x.task_id for x in m.tasks} for t in m.tasks)
    from pacman_ros.tasks.registry import get_family

    assert [t.task_id for t in m.tasks] == [t.task_id for t in get_family("halfcheetah_vel").tasks("train")]
