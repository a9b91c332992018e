"""A simulator whose state goes NaN (or beyond MuJoCo's 1e10 limit) in the middle of an episode.

The product requirement is "episode ended and reported, never a crash"; the sim node builds on what
TaskEnv.step returns. MuJoCo notices the bad state, counts a warning and silently resets the model to its
initial pose (its auto-reset), so step() does not crash and its observation is finite (the reward too, but
for one case noted below): a finiteness check on obs and reward cannot see it. TaskEnv reads those
warnings: the step ends the episode (truncated, with info["fault"] saying why) and the next one needs a
reset.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
import pytest

W = mujoco.mjtWarning


def _qvel(value: float) -> Callable[[mujoco.MjData], None]:
    def corrupt(data: mujoco.MjData) -> None:
        data.qvel[:] = value

    return corrupt


def _qpos_nan(data: mujoco.MjData) -> None:
    data.qpos[:] = np.nan


# how the state goes bad -> (corruption, the MuJoCo warning that detects it)
CORRUPTIONS: dict[str, tuple[Callable[[mujoco.MjData], None], W]] = {
    "qvel NaN": (_qvel(np.nan), W.mjWARN_BADQVEL),
    "qvel 1e12": (_qvel(1e12), W.mjWARN_BADQVEL),
    "qpos NaN": (_qpos_nan, W.mjWARN_BADQPOS),
}
# HalfCheetah's velocity is (x after - x before) / dt, and x before is the NaN just written: that reward is NaN
# (which the sim node's finiteness check does see). Every other case comes out entirely finite.
NAN_REWARD = {("halfcheetah_vel", "qpos NaN")}


@pytest.mark.parametrize("case", sorted(CORRUPTIONS))
def test_a_bad_state_never_crashes_the_step_and_mujoco_detects_it(
    sim_family_name: str, case: str, mujoco_log_here: Path, start_episode: Callable
) -> None:
    corrupt, warning = CORRUPTIONS[case]
    env = start_episode(sim_family_name, 0, 5)
    data = env.unwrapped.data
    seen = data.warning[warning].number
    corrupt(data)
    obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
    assert data.warning[warning].number == seen + 1  # MuJoCo saw it ...
    assert np.all(np.isfinite(obs))  # ... and reset the state
    assert np.isnan(float(reward)) if (sim_family_name, case) in NAN_REWARD else np.isfinite(float(reward))
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert info["task_id"] == env.task.task_id and env.elapsed_steps == 6
    assert mujoco_log_here.is_file()  # its warning went to the test's own directory, not the repository
    env.close()


@pytest.mark.parametrize("case", sorted(CORRUPTIONS))
def test_a_bad_state_ends_the_episode(
    sim_family_name: str, case: str, mujoco_log_here: Path, start_episode: Callable
) -> None:
    corrupt, _ = CORRUPTIONS[case]
    env = start_episode(sim_family_name, 0, 5)
    corrupt(env.unwrapped.data)
    _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
    try:
        assert terminated or truncated, "the episode went on from MuJoCo's silent reset"
        assert isinstance(info.get("fault"), str) and "unstable" in info["fault"], info.get("fault")
        with pytest.raises(RuntimeError, match="reset"):
            env.step(np.zeros(env.action_space.shape))
    finally:
        env.close()
