"""Distances, coverage and member selection: the one definition of "covered" everything else uses."""

from __future__ import annotations

import numpy as np
import pytest

from pacman_ros.committee.cover import evaluate_cover, pairwise_distance, select_member


def test_pairwise_distance_matches_the_definitions() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(7, 5)), rng.normal(size=(4, 5))
    naive_inf = np.array([[np.max(np.abs(x - y)) for y in b] for x in a])
    naive_l2 = np.array([[np.sqrt(np.sum((x - y) ** 2)) for y in b] for x in a])
    np.testing.assert_allclose(pairwise_distance(a, b), naive_inf, rtol=0, atol=1e-15)
    np.testing.assert_allclose(pairwise_distance(a, b, "l2"), naive_l2, rtol=1e-14)
    assert pairwise_distance(a, a).diagonal().max() == 0.0


@pytest.mark.parametrize(
    ("a", "b", "norm", "match"),
    [
        (np.zeros((2, 3)), np.zeros((2, 4)), "linf", "3 columns"),
        (np.zeros(3), np.zeros((2, 3)), "linf", "2-D"),
        (np.zeros((2, 3)), np.zeros((2, 3)), "l1", "norm must be one of"),
        (np.full((2, 3), np.nan), np.zeros((2, 3)), "linf", "finite"),
        (np.array([["a"]]), np.array([["b"]]), "linf", "numbers"),
    ],
)
def test_pairwise_distance_rejects_bad_input(a: np.ndarray, b: np.ndarray, norm: str, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        pairwise_distance(a, b, norm)  # type: ignore[arg-type]


def test_evaluate_cover_reports_overlaps_and_uncovered_tasks() -> None:
    params = np.array([[0.0], [0.5], [1.0], [1.5], [5.0]])
    cover = evaluate_cover(params, np.array([[0.5], [1.0]]), epsilon=0.5)
    assert cover.memberships == [[0, 1, 2], [1, 2, 3]]  # the boundary (distance == epsilon) is inside
    assert cover.uncovered == [4]
    assert cover.coverage == pytest.approx(0.8)
    assert cover.covered == 4 and cover.k == 2


def test_linf_and_l2_covers_differ_on_a_corner() -> None:
    params = np.array([[0.9, 0.9]])
    reps = np.zeros((1, 2))
    assert evaluate_cover(params, reps, 1.0, "linf").coverage == 1.0
    assert evaluate_cover(params, reps, 1.0, "l2").coverage == 0.0


@pytest.mark.parametrize("epsilon", [0.0, -1.0, float("nan"), float("inf")])
def test_evaluate_cover_rejects_a_bad_epsilon(epsilon: float) -> None:
    with pytest.raises(ValueError, match="epsilon"):
        evaluate_cover(np.zeros((2, 1)), np.zeros((1, 1)), epsilon)


def test_select_member_picks_the_nearest_and_flags_out_of_cover() -> None:
    reps = np.array([[0.0, 0.0], [2.0, 0.0]])
    near = select_member(np.array([1.8, 0.1]), reps, 0.5)
    assert (near.member, near.covered) == (1, True)
    assert near.distance == pytest.approx(0.2)
    far = select_member(np.array([1.0, 5.0]), reps, 0.5)
    assert far.covered is False and far.distance == pytest.approx(5.0)
    tie = select_member(np.array([1.0, 0.0]), reps, 1.0)
    assert tie.member == 0  # ties go to the lowest index, deterministically


@pytest.mark.parametrize("theta", [np.zeros(3), np.zeros((1, 2)), np.array([np.nan, 0.0]), ["a", "b"], None])
def test_select_member_rejects_bad_parameters(theta: object) -> None:
    with pytest.raises(ValueError, match="task parameters"):
        select_member(theta, np.zeros((2, 2)), 0.5)  # type: ignore[arg-type]
