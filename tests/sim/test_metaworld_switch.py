"""A live Meta-World environment switched between tasks runs the other task: its reward, its success."""

from __future__ import annotations

import numpy as np
import pytest
from metaworld.policies import SawyerDrawerCloseV3Policy, SawyerReachV3Policy

from pacman_ros.sim.env import make_env
from pacman_ros.tasks.registry import get_family


def rollout(env, policy, steps: int, seed: int | None = None) -> tuple[list[float], bool]:
    """Rewards of a scripted episode and whether Meta-World reported success in it."""
    obs, _ = env.reset(seed=seed)
    rewards, success = [], False
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(policy.get_action(obs))
        rewards.append(reward)
        success = success or info["success"]
        if terminated or truncated:
            break
    return rewards, success


@pytest.mark.filterwarnings("ignore:Constant\\(s\\) may be too high")  # Meta-World's own scripted policies
def test_switching_a_live_env_between_two_tasks_gives_the_other_tasks_reward_and_success() -> None:
    family = get_family("metaworld_mt50")
    drawer, reach = family.get_task("drawer-close-v3"), family.get_task("reach-v3")
    live = make_env(family, drawer, seed=11)
    rewards_a, success_a = rollout(live, SawyerDrawerCloseV3Policy(), 120)
    assert success_a

    assert live.set_task(reach) is True  # another MuJoCo model: a reset must come first
    with pytest.raises(RuntimeError, match="reset"):
        live.step(np.zeros(4))
    obs, info = live.reset(seed=5)
    assert info["task_id"] == "reach-v3"
    reference = make_env(family, reach, seed=5)
    reference_obs, _ = reference.reset(seed=5)
    np.testing.assert_array_equal(obs, reference_obs)  # the live env now *is* a reach environment

    policy = SawyerReachV3Policy()
    live_rewards, reference_rewards, live_success = [], [], []
    for _ in range(60):
        action = policy.get_action(obs)
        obs, reward, _, _, info = live.step(action)
        ref_obs, ref_reward, _, _, ref_info = reference.step(action)
        live_rewards.append(reward)
        reference_rewards.append(ref_reward)
        live_success.append(info["success"])
        assert info["task_id"] == "reach-v3" and info["success"] == ref_info["success"]
    np.testing.assert_allclose(live_rewards, reference_rewards, rtol=0, atol=1e-12)
    assert any(live_success)  # reach's own success test fires in the switched env

    assert live.set_task(drawer) is True  # and back: the drawer task again, reward for reward
    rewards_back, success_back = rollout(live, SawyerDrawerCloseV3Policy(), 120, seed=9)
    fresh = make_env(family, drawer, seed=0)
    rewards_fresh, _ = rollout(fresh, SawyerDrawerCloseV3Policy(), 120, seed=9)
    assert success_back
    np.testing.assert_allclose(rewards_back, rewards_fresh, rtol=0, atol=1e-12)
    for env in (live, reference, fresh):
        env.close()


def test_meta_world_goals_are_randomised_per_episode_and_fixed_by_the_seed() -> None:
    family = get_family("metaworld_mt50")

    def goals(seed: int) -> np.ndarray:
        env = make_env(family, family.get_task("reach-v3"), seed=seed)
        return np.stack([env.reset()[0][36:39] for _ in range(3)])

    first = goals(0)
    assert not np.allclose(first[0], first[1])  # a new goal each episode, as in Meta-World's MT benchmarks
    np.testing.assert_array_equal(first, goals(0))
    assert not np.allclose(first, goals(1))
