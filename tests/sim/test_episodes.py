"""The sim node's episode and fault logic on a real MuJoCo environment, without DDS: a recording sink
stands where the node's publishers are."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pacman_ros.sim.env import make_env
from pacman_ros.sim.episodes import SimEpisodes, StepOutcome
from pacman_ros.tasks.registry import get_family
from tests.sim.episode_recorder import Recorder


def test_only_the_selected_member_acts_and_nobody_before_a_selection() -> None:
    family = get_family("halfcheetah_vel")
    recorder = Recorder()
    episodes = SimEpisodes(make_env(family, seed=0), recorder)
    recorder.episodes = episodes
    episodes.start_episode()
    assert not episodes.member_ok(0) and not episodes.member_ok(-1)
    episodes.take_selection(2, "", np.array([0.5]), sequence=1)
    assert episodes.member_ok(2) and not episodes.member_ok(1)
    assert episodes.env.task.task_id == "vel_0.500"


def test_a_step_reports_its_observation_then_the_step(sim: tuple[SimEpisodes, Recorder]) -> None:
    episodes, recorder = sim
    assert episodes.apply(np.zeros(6), 1) is StepOutcome.STEPPED
    assert recorder.events == [("obs", 0, 1, False), ("stepped",)]
    assert (episodes.steps, episodes.last_member) == (1, 1)


def test_the_episode_ends_at_the_family_length_with_its_result_and_the_next_starts(
    sim: tuple[SimEpisodes, Recorder],
) -> None:
    episodes, recorder = sim
    for _ in range(200):
        episodes.apply(np.full(6, 0.1), 1)
    result = [e[1] for e in recorder.events if e[0] == "result"]
    assert len(result) == 1 and result[0].length == 200 and result[0].member == 1
    assert result[0].task_id == "vel_1.000" and np.isfinite(result[0].episode_return)
    assert (episodes.episode, episodes.step) == (1, 0)
    assert recorder.events[-1] == ("obs", 1, 0, False)  # the new episode's first state


def test_a_wrong_sized_action_is_refused_and_changes_nothing(sim: tuple[SimEpisodes, Recorder]) -> None:
    episodes, recorder = sim
    qpos = episodes.env.unwrapped.data.qpos.copy()
    assert episodes.apply(np.zeros(5), 1) is StepOutcome.REFUSED
    assert recorder.kinds() == ["refusal"] and episodes.refused == 1 and episodes.step == 0
    assert np.array_equal(qpos, episodes.env.unwrapped.data.qpos)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_non_finite_action_ends_the_episode_with_a_fault(sim: tuple[SimEpisodes, Recorder], bad: float) -> None:
    episodes, recorder = sim
    episodes.apply(np.zeros(6), 1)
    recorder.events.clear()
    action = np.zeros(6)
    action[3] = bad
    assert episodes.apply(action, 1) is StepOutcome.BAD_ACTION
    assert recorder.kinds() == ["fault", "obs", "result", "obs"]  # reason, last state truncated, result, new episode
    events = recorder.without_info()
    assert "non-finite action from member 1" in events[0][1]
    assert events[1] == ("obs", 0, 1, True) and events[2][1].length == 1
    assert (episodes.episode, episodes.step, episodes.faults) == (1, 0, 1)


def test_a_simulator_state_gone_bad_ends_the_episode_and_the_next_is_clean(
    sim: tuple[SimEpisodes, Recorder], mujoco_log_here: Path
) -> None:
    episodes, recorder = sim
    data = episodes.env.unwrapped.data
    data.qvel[:] = 1e12  # MuJoCo catches it and resets the model; the env reports a fault
    assert episodes.apply(np.zeros(6), 1) is StepOutcome.STEPPED
    assert "fault" in recorder.kinds() and "result" in recorder.kinds()
    assert episodes.faults == 1 and episodes.episode == 1
    assert episodes.apply(np.zeros(6), 1) is StepOutcome.STEPPED and episodes.faults == 1


def test_a_switch_to_another_target_goes_on_in_the_running_episode(sim: tuple[SimEpisodes, Recorder]) -> None:
    episodes, recorder = sim
    for _ in range(3):
        episodes.apply(np.zeros(6), 1)
    recorder.events.clear()
    episodes.take_selection(0, "vel_2.000", np.array([2.0]), sequence=2)
    assert episodes.gate == 0 and episodes.env.task.task_id == "vel_2.000"
    assert recorder.kinds() == ["obs"] and (episodes.episode, episodes.step) == (0, 3)  # resent, no new episode
    assert episodes.episode_task_id == "vel_2.000"


def test_a_selection_naming_no_task_keeps_the_task_and_reports_a_fault(sim: tuple[SimEpisodes, Recorder]) -> None:
    episodes, recorder = sim
    episodes.take_selection(2, "vel_9.000", np.array([9.0]), sequence=3)
    assert episodes.gate == 2 and episodes.env.task.task_id == "vel_1.000"
    assert recorder.kinds() == ["fault", "obs"] and "selection 3 names no task" in recorder.without_info()[0][1]


def test_a_reset_ends_a_played_episode_without_a_fault(sim: tuple[SimEpisodes, Recorder]) -> None:
    episodes, recorder = sim
    episodes.restart("reset requested", fault=False)  # nothing played yet: no result
    assert recorder.kinds() == ["obs"] and episodes.episode == 1
    episodes.apply(np.zeros(6), 1)
    recorder.events.clear()
    episodes.restart("reset requested", fault=False)
    assert recorder.kinds() == ["obs", "result", "obs"] and episodes.faults == 0 and episodes.episode == 2
