"""The recentre polish: members move to the midrange of their tasks or swap for free centres, never losing coverage."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pacman_ros.committee.budget import Budget
from pacman_ros.committee.cover import evaluate_cover
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.committee.recentre import recentre_members
from pacman_ros.tools.cluster import main


@pytest.mark.parametrize("seed", range(12))
def test_coverage_never_falls_and_members_keep_their_tasks_when_nothing_swaps(seed: int) -> None:
    rng = np.random.default_rng(seed)
    d = int(rng.choice([1, 2, 5, 40]))
    params = rng.normal(size=(4, d))[rng.integers(0, 4, 120)] * 2 + rng.uniform(-0.4, 0.4, (120, d))
    eps, k = float(rng.uniform(0.3, 0.8)), int(rng.integers(1, 6))
    reps = params[rng.choice(120, k, replace=False)] if seed % 2 else rng.normal(size=(k, d))
    before = evaluate_cover(params, reps, eps)
    after = evaluate_cover(params, recentre_members(params, reps, eps, seed=seed), eps)
    assert after.covered >= before.covered
    grown = evaluate_cover(params, recentre_members(params, reps, eps, samples=1, seed=seed), eps)
    assert grown.covered >= before.covered


def test_a_wide_cluster_no_task_centred_ball_covers_is_covered_from_its_midrange() -> None:
    """64-d box noise of half-width 0.5 under eps 0.6: a task's ball holds only itself; the cluster's middle all."""
    rng = np.random.default_rng(0)
    params = rng.uniform(-0.5, 0.5, (300, 64))
    assert evaluate_cover(params, params[:1], 0.6).covered == 1
    reps = recentre_members(params, params[:1], 0.6)
    assert evaluate_cover(params, reps, 0.6).coverage == 1.0


def test_an_idle_member_moves_to_the_cluster_nobody_covers() -> None:
    rng = np.random.default_rng(1)
    params = np.concatenate([rng.uniform(-0.2, 0.2, (50, 8)), 5.0 + rng.uniform(-0.2, 0.2, (70, 8))])
    reps = params[[0, 1]]  # both members on the first cluster: the second member has no task of its own
    assert evaluate_cover(params, reps, 0.5).covered == 50
    assert evaluate_cover(params, recentre_members(params, reps, 0.5), 0.5).coverage == 1.0


def test_a_cover_nothing_improves_comes_back_unchanged() -> None:
    params = np.array([[0.0], [0.1], [3.0], [3.2]])
    reps = np.array([[0.05], [3.1]])  # full coverage already
    np.testing.assert_array_equal(recentre_members(params, reps, 0.5), reps)
    # Member 0's midrange (0.4) would also reach 0.6, but member 1 covers it already: no gain, no move.
    full = np.array([[0.0], [0.6]])
    np.testing.assert_array_equal(recentre_members(np.array([[0.4], [0.6]]), full, 0.5), full)
    np.testing.assert_array_equal(recentre_members(np.array([[0.4], [0.6]]), full[:1], 0.5), [[0.4]])  # alone: grows
    far = np.array([[10.0]])
    np.testing.assert_array_equal(recentre_members(params[:1], far, 0.5, "l2"), far)  # L2: not polished


def test_the_budget_changes_nothing() -> None:
    rng = np.random.default_rng(2)
    params = rng.normal(size=(3, 30))[rng.integers(0, 3, 400)] * 3 + rng.uniform(-0.5, 0.5, (400, 30))
    reps = params[:3]
    np.testing.assert_array_equal(
        recentre_members(params, reps, 0.6), recentre_members(params, reps, 0.6, budget=Budget(max_memory=1 << 20))
    )


def test_bad_samples_are_refused() -> None:
    with pytest.raises(ValueError, match="samples"):
        recentre_members(np.zeros((3, 2)), np.zeros((1, 2)), 0.5, samples=0)


def test_cli_no_recentre_keeps_gea_on_tasks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    file = tmp_path / "line.npz"
    np.savez(file, params=np.array([0.0, 1.0, 2.0, 3.0]))
    base = ["--tasks", str(file), "--k", "2", "--epsilon", "0.5", "--method", "gea", "--json"]
    assert main([*base, "--out", str(tmp_path / "a")]) == 0
    polished = json.loads(capsys.readouterr().out)
    assert polished["coverage"] == 1.0 and sorted(polished["representatives"]) == [[0.5], [2.5]]
    assert load_manifest(tmp_path / "a").coverage == 1.0  # free centres are fine for the manifest
    assert main([*base, "--no-recentre"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert plain["coverage"] == 0.5 and all(r[0] in (0.0, 1.0, 2.0, 3.0) for r in plain["representatives"])
