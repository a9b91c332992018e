"""The selector's book of grow requests (committee/grow_requests.py): the modes, the bound, the rate limit, one
request at a time, and a task never asked for twice."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from pacman_ros.committee.grow_requests import (
    ACCEPTED,
    ASKED,
    FAILED,
    TRAINING,
    UNDONE,
    GrowBook,
    GrowRequestError,
)


def ask(book: GrowBook, velocity: float, now: float, k: int = 3, grown: list[np.ndarray] | None = None) -> Any:
    return book.consider(f"vel_{velocity:.3f}", np.array([velocity]), 1, 0.4, k, grown or [], now)


def test_off_asks_nothing_ask_waits_for_accept_and_auto_is_accepted_at_once() -> None:
    assert ask(GrowBook("off", 8, 0.0, 100), 1.0, 0.0) is None
    asked = ask(GrowBook("ask", 8, 0.0, 100), 1.0, 0.0)
    assert asked is not None and asked.state == ASKED and asked.id == "grow_1"
    assert "pacman-ctl grow --accept grow_1" in asked.message
    auto = ask(GrowBook("auto", 8, 0.0, 100), 1.0, 0.0)
    assert auto is not None and auto.state == ACCEPTED and auto.steps_total == 100


def test_one_request_at_a_time_then_the_rate_limit_then_the_bound() -> None:
    book = GrowBook("ask", 4, 10.0, 100)
    first = ask(book, 1.0, 0.0)
    assert first is not None
    assert ask(book, 2.0, 20.0) is None, "a second request while the first is open"
    first.state = FAILED  # closed
    assert ask(book, 2.0, 5.0) is None, "within grow_interval_s of the last"
    second = ask(book, 2.0, 10.0)
    assert second is not None and second.id == "grow_2"
    second.state = UNDONE
    assert ask(book, 2.5, 100.0, k=4) is None, "at max_members"
    assert ask(book, 2.5, 100.0, k=3) is not None


def test_a_task_asked_for_before_or_grown_for_is_not_asked_again() -> None:
    book = GrowBook("ask", 8, 0.0, 100)
    request = ask(book, 1.0, 0.0)
    assert request is not None
    request.state = FAILED  # a failed request is retried by hand, not asked again
    assert ask(book, 1.0, 1.0) is None
    assert ask(book, 2.0, 1.0, grown=[np.array([2.0])]) is None, "a member was grown for it"
    assert ask(book, 2.0, 1.0) is not None


def test_accept_and_retry_take_only_the_states_they_are_for() -> None:
    book = GrowBook("ask", 8, 0.0, 100)
    request = ask(book, 1.0, 0.0)
    assert request is not None
    with pytest.raises(GrowRequestError, match="no grow request 'grow_9' \\(requests: grow_1\\)"):
        book.accept("grow_9")
    with pytest.raises(GrowRequestError, match="grow_1 is asked, not failed"):
        book.retry("grow_1")
    assert book.accept("grow_1").state == ACCEPTED
    with pytest.raises(GrowRequestError, match="grow_1 is accepted, not asked"):
        book.accept("grow_1")
    request.state = FAILED
    assert book.retry("grow_1").state == ACCEPTED
    request.state = TRAINING


@pytest.mark.parametrize(
    ("args", "refusal"),
    [
        (("sometimes", 8, 0.0, 100), "grow is 'sometimes': expected one of off, ask, auto"),
        (("ask", 8, 0.0, 0), "grow_steps is 0: expected env steps >= 1"),
        (("ask", 8, -1.0, 100), "grow_interval_s is -1.0: expected seconds >= 0"),
    ],
)
def test_bad_settings_are_refused_in_one_line(args: tuple, refusal: str) -> None:
    with pytest.raises(ValueError, match=f"^{refusal}$"):
        GrowBook(*args)


def test_a_bound_below_the_committee_is_refused_when_growth_is_on() -> None:
    with pytest.raises(ValueError, match="^max_members is 2, below the committee's K=3$"):
        GrowBook("ask", 2, 0.0, 100).check_bound(3)
    GrowBook("off", 2, 0.0, 100).check_bound(3)


def test_ids_go_on_past_the_ones_an_earlier_selector_used() -> None:
    book = GrowBook("ask", 8, 0.0, 100, taken=frozenset({"grow_1", "grow_3"}))
    first = ask(book, 1.0, 0.0)
    assert first is not None and first.id == "grow_2"
    first.state = FAILED
    second = ask(book, 2.0, 0.0)
    assert second is not None and second.id == "grow_4"
