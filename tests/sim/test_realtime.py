"""The real-time sim's zero-order hold and watchdog, and the lock-step acceptance check, on a real MuJoCo
environment without DDS: the watchdog's reports are recorded where the node logs and publishes them."""

from __future__ import annotations

import numpy as np
import pytest

from pacman_ros.sim.episodes import SimEpisodes
from pacman_ros.sim.realtime import ActionHold, WatchdogChange
from tests.sim.episode_recorder import Recorder

TIMEOUT = 0.1


@pytest.fixture
def hold(sim: tuple[SimEpisodes, Recorder]) -> tuple[ActionHold, list[tuple[WatchdogChange, int, int]]]:
    """A hold over the selected member 1, and every watchdog change with the (episode, step) it was reported at."""
    episodes, _ = sim
    changes: list[tuple[WatchdogChange, int, int]] = []
    return ActionHold(episodes, lambda c: changes.append((c, episodes.episode, episodes.step))), changes


def test_before_any_action_a_tick_applies_the_safe_action_and_trips_the_watchdog_once(
    sim: tuple[SimEpisodes, Recorder], hold: tuple[ActionHold, list]
) -> None:
    episodes, _ = sim
    h, changes = hold
    h.tick(1.0, TIMEOUT)
    h.tick(1.02, TIMEOUT)
    assert (episodes.step, episodes.last_member, h.safe_steps, h.watchdog_active) == (2, -1, 2, True)
    assert len(changes) == 1 and changes[0][0].tripped
    assert changes[0][0].message == (
        "watchdog: no valid action from member 1 yet (timeout 0.1 s): applying the safe action (zeros)"
    )
    assert changes[0][1:] == (0, 0)  # reported before the tick's step


def test_a_held_action_is_applied_every_tick_and_counted_fresh_once(
    sim: tuple[SimEpisodes, Recorder], hold: tuple[ActionHold, list]
) -> None:
    episodes, _ = sim
    h, changes = hold
    assert h.offer(0, 0, 1, np.full(6, 0.2), now=1.0)
    for now in (1.01, 1.03, 1.05):
        h.tick(now, TIMEOUT)
    assert (episodes.step, episodes.last_member, h.fresh_ticks, h.safe_steps) == (3, 1, 1, 0)
    assert not changes and not h.watchdog_active


def test_only_the_newest_action_of_the_selected_member_in_a_started_episode_is_held(
    sim: tuple[SimEpisodes, Recorder], hold: tuple[ActionHold, list]
) -> None:
    episodes, _ = sim
    h, _ = hold
    assert h.offer(0, 3, 1, np.zeros(6), now=1.0)
    assert not h.offer(0, 2, 1, np.ones(6), now=1.01)  # older than the held one
    assert not h.offer(1, 0, 1, np.ones(6), now=1.01)  # an episode that has not started
    assert not h.offer(0, 4, 0, np.ones(6), now=1.01)  # not the selected member
    assert not h.offer(0, 3, 1, np.full(6, 0.5), now=1.02)  # its second answer to a step (a resent observation)
    assert np.array_equal(h.action, np.zeros(6)) and h.held_at == 1.0
    episodes.take_selection(2, "vel_1.000", np.array([1.0]), sequence=2)
    h.tick(1.03, TIMEOUT)
    assert episodes.last_member == 1  # held across the switch until member 2's first action
    assert h.offer(0, 1, 2, np.zeros(6), now=1.04) is False and h.offer(0, 4, 2, np.zeros(6), now=1.04)


def test_a_stale_action_gives_the_safe_action_until_actions_come_back(
    sim: tuple[SimEpisodes, Recorder], hold: tuple[ActionHold, list]
) -> None:
    episodes, _ = sim
    h, changes = hold
    h.offer(0, 0, 1, np.zeros(6), now=1.0)
    h.tick(1.05, TIMEOUT)
    h.tick(1.25, TIMEOUT)  # 0.25 s old
    assert h.watchdog_active and episodes.last_member == -1 and h.safe_steps == 1
    assert changes[-1][0].message.startswith("watchdog: no valid action from member 1 for 0.250 s (timeout 0.1 s)")
    assert changes[-1][1:] == (0, 1)
    h.offer(0, 2, 1, np.zeros(6), now=1.26)
    h.tick(1.27, TIMEOUT)
    assert not h.watchdog_active and episodes.last_member == 1
    assert [c.tripped for c, _, _ in changes] == [True, False]
    assert changes[-1][0].message == "watchdog: actions from member 1 are back"


def test_a_non_finite_held_action_is_dropped_and_the_safe_action_follows(
    sim: tuple[SimEpisodes, Recorder], hold: tuple[ActionHold, list]
) -> None:
    episodes, _ = sim
    h, _ = hold
    h.offer(0, 5, 1, np.full(6, np.nan), now=1.0)
    h.tick(1.01, TIMEOUT)  # the episode ends with a fault
    assert h.action is None and episodes.faults == 1 and episodes.episode == 1
    h.tick(1.02, TIMEOUT)
    assert episodes.last_member == -1 and h.safe_steps == 1
    assert h.offer(1, 0, 1, np.zeros(6), now=1.03)  # nothing held: any answer of the running episode


def test_lockstep_takes_only_the_answer_to_the_current_step_from_the_selected_member(
    sim: tuple[SimEpisodes, Recorder],
) -> None:
    episodes, _ = sim
    episodes.apply(np.zeros(6), 1)
    assert episodes.answers(0, 1, 1)
    assert not episodes.answers(0, 0, 1) and not episodes.answers(1, 1, 1) and not episodes.answers(0, 1, 0)


def test_answered_says_whether_the_held_action_answers_the_observation_sent_last(
    sim: tuple[SimEpisodes, Recorder], hold: tuple[ActionHold, list]
) -> None:
    """What the real-time sim asks before it sends an observation again within a tick."""
    episodes, _ = sim
    h, _ = hold
    assert not h.answered()  # nothing held yet
    assert h.offer(0, 0, 1, np.zeros(6), now=1.0)
    assert h.answered()
    h.tick(1.01, TIMEOUT)  # the step sends the observation of step 1
    assert episodes.step == 1 and not h.answered()
    assert h.offer(0, 1, 1, np.zeros(6), now=1.015) and h.answered()
    h.tick(1.03, TIMEOUT)
    assert h.fresh_ticks == 2  # each tick applied an action that came since the tick before


def test_a_resend_repeats_the_observation_as_it_was_sent(sim: tuple[SimEpisodes, Recorder]) -> None:
    episodes, _ = sim
    sent: list[tuple[np.ndarray, float, bool, bool, bool]] = []
    episodes.sink = type("Sink", (Recorder,), {"observation": lambda self, *args: sent.append(args)})()
    episodes.apply(np.full(6, 0.3), 1)
    episodes.resend()
    (obs, reward, *flags), again = sent
    assert reward != 0.0 and again[1] == reward and list(again[2:]) == flags
    assert np.array_equal(again[0], obs)
