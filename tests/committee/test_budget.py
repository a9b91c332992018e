"""Chunked against unchunked: the memory budget changes how much is held at once, never a result.

A 1 MiB budget cuts every distance and coverage computation into many small chunks; the answers
must equal those of the default budget and of the dense formulas the package used before chunking.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pacman_ros.committee import build_cover
from pacman_ros.committee.budget import Budget, BudgetError, parse_size
from pacman_ros.committee.cover import GROUP_LEAF, _box_groups, evaluate_cover, pairwise_distance, within
from pacman_ros.committee.gea import gea_cover, greedy_max_coverage, lazy_greedy, refine_picks
from pacman_ros.committee.gradient import GradientConfig, gradient_cover
from pacman_ros.tools.cluster import main

TINY = Budget(max_memory=1 << 20)  # chunks of 256 KiB


def dense_greedy(covers: np.ndarray, k: int) -> list[int]:
    """The greedy as it was before it went lazy: one full score vector per pick."""
    n = covers.shape[0]
    total, uncovered = covers.sum(axis=0).astype(np.float64), np.ones(n)
    picks: list[int] = []
    for _ in range(k):
        score = (uncovered @ covers).astype(np.float64) * (n + 1) + total
        score[picks] = -1.0
        picks.append(int(np.argmax(score)))
        uncovered[covers[:, picks[-1]]] = 0.0
    return picks


def dense_refine(covers: np.ndarray, picks: list[int]) -> list[int]:
    """The local search as it was before it went lazy: every candidate's gain at every swap."""
    picks, moved = list(picks), True
    while moved:
        moved = False
        for j in range(len(picks)):
            rest = np.delete(np.asarray(picks), j)
            missed = ~covers[:, rest].any(axis=1) if rest.size else np.ones(covers.shape[0], dtype=bool)
            gain = missed.astype(np.float64) @ covers
            if gain[int(np.argmax(gain))] > gain[picks[j]]:
                picks[j], moved = int(np.argmax(gain)), True
    return picks


@pytest.mark.parametrize(("n", "m", "d"), [(300, 200, 1), (250, 180, 2), (120, 90, 40), (60, 50, 700)])
@pytest.mark.parametrize("norm", ["linf", "l2"])
def test_chunked_coverage_equals_the_dense_formula(n: int, m: int, d: int, norm: str) -> None:
    rng = np.random.default_rng(n + d)
    a, b = rng.normal(size=(n, d)), rng.normal(size=(m, d))
    a[:5] = b[:5]  # exact zeros and boundary cases
    diff = a[:, None, :] - b[None, :, :]
    dense = np.abs(diff).max(axis=2) if norm == "linf" else np.sqrt(np.einsum("nmd,nmd->nm", diff, diff))
    eps = float(np.quantile(dense, 0.3))  # a radius that some pairs meet exactly
    np.testing.assert_array_equal(pairwise_distance(a, b, norm, TINY), dense)  # type: ignore[arg-type]
    np.testing.assert_array_equal(pairwise_distance(a, b, norm), dense)  # type: ignore[arg-type]
    np.testing.assert_array_equal(within(a, b, eps, norm, TINY), dense <= eps)  # type: ignore[arg-type]
    np.testing.assert_array_equal(within(a, b, eps, norm), dense <= eps)  # type: ignore[arg-type]
    small, default = evaluate_cover(a, b[:7], eps, norm, TINY), evaluate_cover(a, b[:7], eps, norm)  # type: ignore[arg-type]
    assert small.memberships == default.memberships and small.uncovered == default.uncovered
    assert small.memberships == [np.flatnonzero(dense[:, j] <= eps).tolist() for j in range(7)]


@pytest.mark.parametrize(("d", "spread"), [(12, 0.2), (60, 0.3), (300, 0.25), (20, 3.0)])
def test_box_certificates_give_the_dense_booleans(d: int, spread: float) -> None:
    """Many columns in d > 8: whole boxes of columns are settled inside or apart; results stay the dense ones."""
    rng = np.random.default_rng(d)
    widths = rng.uniform(0.3, 1.0, 6) * spread
    label = rng.integers(0, 6, 900)
    b = rng.normal(size=(6, d))[label] * 2 + rng.uniform(-1, 1, (900, d)) * widths[label, None]
    a = np.concatenate([b[:40], rng.normal(size=(20, d)) * 2])
    dense = np.abs(a[:, None, :] - b[None, :, :]).max(axis=2)
    for eps in (float(np.quantile(dense, 0.2)), 0.6, float(dense[3, 7])):  # the last: a pair exactly at eps
        np.testing.assert_array_equal(within(a, b, eps), dense <= eps)
        np.testing.assert_array_equal(within(a, b, eps, budget=TINY), dense <= eps)
    order, cuts = _box_groups(b)
    assert sorted(order.tolist()) == list(range(900)) and np.diff(cuts).max() <= GROUP_LEAF


@pytest.mark.parametrize("seed", range(8))
def test_lazy_greedy_and_lazy_refine_make_the_dense_picks(seed: int) -> None:
    rng = np.random.default_rng(seed)
    covers = rng.random((80, 60)) < rng.uniform(0.03, 0.3)
    covers[:, 7] = covers[:, 3]  # duplicate columns: ties must go to the lower index
    k = int(rng.integers(1, 9))
    assert greedy_max_coverage(covers, k) == dense_greedy(covers, k)
    picks = dense_greedy(covers, k)
    assert refine_picks(covers, picks) == dense_refine(covers, picks)
    assert lazy_greedy(np.ascontiguousarray(covers.T), k) == dense_greedy(covers, k)


def test_every_method_gives_the_same_cover_under_a_tiny_budget(instances: dict) -> None:
    for name in ("velocities_1d_fine", "uniform_2d", "gaussian_3d"):
        params, k, eps = instances[name]
        for method in ("gia", "gea", "kmeans"):
            a, b = build_cover(params, k, eps, method), build_cover(params, k, eps, method, budget=TINY)
            np.testing.assert_array_equal(a.representatives, b.representatives)
            assert a.memberships == b.memberships and a.uncovered == b.uncovered


def test_gea_streams_with_stochastic_greedy_when_the_matrix_does_not_fit() -> None:
    params = np.random.default_rng(0).uniform(0, 1, (1500, 2))  # 1500 x 1500 booleans: over 1 MiB
    exact = gea_cover(params, 6, 0.1, refine=False, recentre=False)
    streamed = gea_cover(params, 6, 0.1, budget=TINY, recentre=False)
    assert streamed.k == 6 and len({tuple(r) for r in streamed.representatives}) == 6
    assert streamed.coverage >= (1 - 1 / math.e - 0.01) * exact.coverage
    sampled = gea_cover(params, 6, 0.1, candidates=100, seed=3, recentre=False)
    assert {tuple(r) for r in sampled.representatives} <= {tuple(p) for p in params}


def test_gradient_minibatch_covers_separated_clusters() -> None:
    rng = np.random.default_rng(0)
    params = rng.normal(size=(4, 16))[rng.integers(0, 4, 900)] * 4 + rng.uniform(-0.3, 0.3, (900, 16))
    cfg = GradientConfig(batch_size=300, minibatch=64, eval_every=50, max_iters=600, restarts=2)
    cover = gradient_cover(params, 4, 0.35, config=cfg)
    assert cover.coverage == 1.0


def test_budget_refusals_name_the_budget_and_what_to_change() -> None:
    with pytest.raises(
        BudgetError,
        match=r"100,000 x 100,000 distance matrix needs 74.5 GiB, over the memory budget of 2.0 GiB \(--max-memory\)",
    ):
        pairwise_distance(np.zeros((100_000, 1)), np.zeros((100_000, 1)))
    with pytest.raises(BudgetError, match="time budget of 1e-09 s"):
        gea_cover(np.random.default_rng(0).uniform(0, 1, (200, 2)), 3, 0.1, budget=Budget(max_seconds=1e-9))
    assert parse_size("2GiB") == 2 << 30 and parse_size("512MiB") == 512 << 20 and parse_size("1000") == 1000
    with pytest.raises(ValueError, match="expected a size"):
        parse_size("lots")


def test_cli_refuses_an_instance_over_the_budget_with_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = tmp_path / "t.npz"
    np.savez(file, params=np.random.default_rng(0).uniform(0, 1, (1000, 2)))
    with pytest.raises(SystemExit) as exit_:
        main(
            ["--tasks", str(file), "--k", "3", "--max-memory", "4MiB", "--method", "gea"]
        )  # smallest epsilon: all pairs
    err = capsys.readouterr().err
    assert (
        exit_.value.code == 2 and "over the memory budget of 4.0 MiB (--max-memory)" in err and "Traceback" not in err
    )
    with pytest.raises(SystemExit) as exit_:
        main(["--tasks", str(file), "--k", "3", "--epsilon", "0.1", "--max-memory", "lots"])
    assert exit_.value.code == 2 and "expected a size" in capsys.readouterr().err
    assert (
        main(
            [
                "--tasks",
                str(file),
                "--k",
                "3",
                "--epsilon",
                "0.1",
                "--method",
                "gea",
                "--candidates",
                "50",
                "--max-memory",
                "4MiB",
                "--json",
            ]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out)["k"] == 3
