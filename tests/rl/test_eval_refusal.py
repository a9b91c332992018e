"""pacman-eval on a damaged committee: the refusal comes before any progress bar and names both hashes
(issue 17, item 5: a new user saw ``0task [00:00, ?task/s]`` on the refusal's line)."""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.tiny_committee import build_committee
from pacman_ros.committee.directory import checkpoint_path, sha256_file
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.tools import evaluate as eval_cli


def test_a_damaged_member_is_refused_before_the_progress_bar_with_both_hashes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    committee = build_committee(tmp_path / "committee")
    member = load_manifest(committee).members[1]
    path = checkpoint_path(committee, member)
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(SystemExit) as exc:
        eval_cli.main(["--committee", str(committee), "--split", "train", "--episodes", "1"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "task/s" not in err and "pacman-eval:" in err and err.startswith("pacman-eval: error:"), err
    held, has = err.index(f"the manifest holds {member.sha256}"), err.index(f"has {sha256_file(path)}")
    assert held < has, err
