"""When a lock-step sim sends an unanswered observation again: soon, then backing off, then the timeout."""

from __future__ import annotations

import math

import pytest

from pacman_ros.sim.resend import AnswerTime, Due, ResendSchedule


def test_resends_back_off_by_doubling_until_the_timeout_starts_over() -> None:
    wait = ResendSchedule()
    wait.restart(10.0, 0.005, 0.1)
    assert wait.deadline == pytest.approx(10.005)
    assert wait.due(10.004) is Due.NOTHING
    times = []
    now = 10.0
    while (due := wait.due(now := wait.deadline)) is Due.RESEND:
        times.append(round(now - 10.0, 6))
    assert times == [0.005, 0.015, 0.035, 0.075]  # 5 ms, then 10, 20, 40 ms later
    assert due is Due.TIMEOUT and now == pytest.approx(10.1)
    wait.restart(now, 0.005, 0.1)
    assert wait.deadline == pytest.approx(10.105)


@pytest.mark.parametrize("resend_after", [0.0, 0.1, 0.5])
def test_no_resends_when_off_or_not_shorter_than_the_timeout(resend_after: float) -> None:
    wait = ResendSchedule()
    wait.restart(0.0, resend_after, 0.1)
    assert wait.resend_at == math.inf and wait.deadline == pytest.approx(0.1)
    assert wait.due(0.099) is Due.NOTHING and wait.due(0.1) is Due.TIMEOUT


def test_slow_answers_push_the_first_resend_out_and_resends_off_stays_off() -> None:
    """A loaded machine answers late rather than loses packets: no resend before 3x the smoothed answer time."""
    answers = AnswerTime()
    assert answers.resend_after(0.005) == 0.005  # nothing timed yet: the floor
    for _ in range(50):
        answers.observe(0.008)
    assert answers.smoothed == pytest.approx(0.008)
    assert answers.resend_after(0.005) == pytest.approx(0.024)
    answers.observe(0.0)
    assert answers.smoothed == pytest.approx(0.007)  # a new answer weighs 1/8, as TCP's smoothed round trip
    assert answers.resend_after(0.0) == 0.0


def test_an_answer_after_a_resend_is_marked_not_to_be_timed() -> None:
    wait = ResendSchedule()
    wait.restart(0.0, 0.005, 0.1)
    assert not wait.resent and wait.started == 0.0
    assert wait.due(0.005) is Due.RESEND and wait.resent
    wait.restart(0.02, 0.005, 0.1)
    assert not wait.resent and wait.started == 0.02
