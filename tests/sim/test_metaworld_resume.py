"""A Meta-World episode snapshotted mid-way and restored into a fresh environment steps on bit for bit.

Meta-World keeps part of its episode in Python (the goal, the path length, the previous frame, reward
constants computed at reset), so the MuJoCo state alone does not resume it: a restored environment that
was never reset used to fail its first step.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from pacman_ros.sim.env import make_env
from pacman_ros.tasks.registry import get_family

FAMILY = get_family("metaworld_mt50")
ALL_TASKS = FAMILY.tasks("train") + FAMILY.tasks("test")


def _steps(env, actions: np.ndarray) -> list[tuple[np.ndarray, float, bool]]:
    out = []
    for action in actions:
        obs, reward, _, _, info = env.step(action)
        out.append((obs, float(reward), bool(info["success"])))
    return out


@pytest.mark.parametrize("task", ALL_TASKS, ids=lambda t: t.task_id)
def test_a_restored_episode_continues_bit_for_bit(task) -> None:
    rng = np.random.default_rng(0)
    running = make_env(FAMILY, task, seed=3)
    running.reset()
    _steps(running, rng.uniform(-1, 1, (20, 4)))
    fields, state = running.snapshot()
    fields = json.loads(json.dumps(fields, allow_nan=False))  # as the resume file stores them
    actions = rng.uniform(-1, 1, (20, 4))
    want = _steps(running, actions)

    fresh = make_env(FAMILY, task, seed=99)  # another seed, never reset: everything comes from the snapshot
    fresh.restore(fields, state)
    got = _steps(fresh, actions)
    for (obs_w, reward_w, success_w), (obs_g, reward_g, success_g) in zip(want, got, strict=True):
        np.testing.assert_array_equal(obs_g, obs_w)
        assert (reward_g, success_g) == (reward_w, success_w)
    running.close()
    fresh.close()


def test_a_snapshot_without_the_python_side_state_continues_with_a_new_goal() -> None:
    """Resume files written before the Python-side state was saved still resume: physics and step count kept."""
    running = make_env(FAMILY, FAMILY.get_task("reach-v3"), seed=3)
    running.reset()
    _steps(running, np.zeros((30, 4)))
    fields, state = running.snapshot()
    del fields["metaworld"]
    fresh = make_env(FAMILY, FAMILY.get_task("reach-v3"), seed=99)
    fresh.restore(fields, state)
    obs, _, _, _, _ = fresh.step(np.zeros(4))
    want, _, _, _, _ = running.step(np.zeros(4))
    np.testing.assert_array_equal(obs[:18], want[:18])  # the same hand and object: the physics were restored
    assert fresh.sawyer_env.curr_path_length == running.sawyer_env.curr_path_length == 31
    assert fresh.elapsed_steps == 31
    running.close()
    fresh.close()
