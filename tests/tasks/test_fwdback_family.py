"""halfcheetah_fwdback: HalfCheetahVel's reward and episodes at targets in [-3, 3], ids with their sign."""

from __future__ import annotations

import numpy as np
import pytest

from pacman_ros.sim.env import make_env
from pacman_ros.tasks.family import DescriptorError
from pacman_ros.tasks.registry import get_family


def test_splits_cover_both_directions_and_match_halfcheetah_vel_in_size() -> None:
    family, vel = get_family("halfcheetah_fwdback"), get_family("halfcheetah_vel")
    train, test = family.params_matrix("train")[:, 0], family.params_matrix("test")[:, 0]
    assert (len(train), len(test), family.max_episode_steps) == (30, 20, vel.max_episode_steps)
    assert train.min() < -1 and train.max() > 1 and not set(train) & set(test)
    assert all(-3 <= v <= 3 for v in np.concatenate([train, test]))


def test_ids_carry_the_sign_and_agree_with_the_parameters() -> None:
    family = get_family("halfcheetah_fwdback")
    task = family.get_task("vel_-1.250")
    assert task.params.tolist() == [-1.25] and family.resolve(params=[-1.25]).task_id == "vel_-1.250"
    assert family.resolve(params=[-0.0001]).task_id == "vel_0.000"  # no "vel_-0.000"
    assert "backward" in task.description
    with pytest.raises(DescriptorError, match="must lie in"):
        family.get_task("vel_-3.500")
    with pytest.raises(DescriptorError, match="halfcheetah_vel"):
        get_family("halfcheetah_vel").get_task("vel_-1.250")  # the [0, 3] family has no negative ids


def test_ball_tasks_stay_inside_the_range_and_the_ball() -> None:
    family = get_family("halfcheetah_fwdback")
    tasks = family.ball_tasks([-2.8], 0.5, 6)
    values = [t.params[0] for t in tasks]
    assert min(values) == -3.0 and max(values) <= -2.3 and all(abs(v + 2.8) <= 0.5 for v in values)


def test_a_backward_target_rewards_running_backward() -> None:
    family = get_family("halfcheetah_fwdback")
    env = make_env(family, family.get_task("vel_-2.000"), seed=0)
    env.reset(seed=0)
    qpos, qvel = env.mujoco_env.init_qpos.copy(), np.zeros(env.mujoco_env.model.nv)
    rewards = {}
    for speed in (-2.0, 2.0):
        qvel[0] = speed
        env.mujoco_env.set_state(qpos, qvel)
        _, reward, *_ = env.step(np.zeros(6))
        rewards[speed] = float(reward)
    assert rewards[-2.0] > rewards[2.0] + 2.0  # |v - target| about 0 against about 4
    env.close()
