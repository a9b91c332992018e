"""A simulator whose state goes NaN (or beyond MuJoCo's 1e10 limit) in the middle of an episode.

The product requirement is "episode ended and reported, never a crash"; the sim node builds on what
TaskEnv.step returns. What holds today: MuJoCo notices the bad state, counts a warning and silently resets
the model to its initial pose (its auto-reset), so step() does not crash and its observation is finite
(the reward too, but for one case noted below). What does not:
TaskEnv does not look at those warnings, so the episode goes on from a teleported state, with nothing in
terminated / truncated / info to say so (and the sim node's finiteness check on obs and reward cannot see
it either). That half is written as a strict xfail until TaskEnv reports it.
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
def test_a_bad_state_never_crashes_the_step_and_mujoco_detects_it(sim_family_name: str, case: str,
                                                                  mujoco_log_here: Path,
                                                                  start_episode: Callable) -> None:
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


@pytest.mark.xfail(strict=True, reason=(
    "sim_bridge: TaskEnv.step() does not detect MuJoCo's instability warnings (mjWARN_BADQPOS / BADQVEL / "
    "BADQACC): MuJoCo resets the model to its initial pose and the episode goes on with terminated=False, "
    "truncated=False and nothing in info; the sim node's isfinite(obs, reward) check cannot see it. Expected: "
    "the step that hit the instability ends the episode (terminated or truncated, and info saying why) and "
    "step() then needs a reset. E.g. compare data.warning[...].number before and after the inner step, or "
    "disable MuJoCo's auto-reset (mjDSBL_AUTORESET) so NaN reaches obs and reward."))
@pytest.mark.parametrize("case", sorted(CORRUPTIONS))
def test_a_bad_state_ends_the_episode(sim_family_name: str, case: str, mujoco_log_here: Path,
                                      start_episode: Callable) -> None:
    corrupt, _ = CORRUPTIONS[case]
    env = start_episode(sim_family_name, 0, 5)
    corrupt(env.unwrapped.data)
    _, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape))
    try:
        assert terminated or truncated, "the episode went on from MuJoCo's silent reset"
        with pytest.raises(RuntimeError, match="reset"):
            env.step(np.zeros(env.action_space.shape))
    finally:
        env.close()
