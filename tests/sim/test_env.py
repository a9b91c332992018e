"""TaskEnv on real MuJoCo: Gymnasium's checker, rewards at known states, live task switches, seeding, joints."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from pacman_ros.sim.env import TASK_VELOCITY, TaskEnv, make_env
from pacman_ros.tasks.family import DescriptorError, Task
from pacman_ros.tasks.registry import get_family

FAMILIES = ["halfcheetah_vel", "humanoid_dir", "metaworld_mt50", "metaworld_mt50_phi3"]


@pytest.mark.parametrize("name", FAMILIES)
def test_every_family_env_passes_gymnasiums_checker_resets_and_steps(name: str) -> None:
    env = make_env(name, seed=0)
    assert isinstance(env, TaskEnv) and env.family.name == name
    assert env.mujoco_env.dt == pytest.approx(env.family.control_period_s)  # the period a committee records
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "wrapped env" and "unbounded Box" notices, both expected
        check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float64 and obs in env.observation_space
    assert info["task_id"] == env.task.task_id
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs.dtype == np.float64 and np.isfinite(reward)
    assert isinstance(info["success"], bool) and info["task_id"] == env.task.task_id
    env.close()


def _step_from_state(env: TaskEnv, qpos: np.ndarray, qvel: np.ndarray, action: np.ndarray) -> tuple[float, float]:
    """Reward and measured forward velocity of one step taken from a given state."""
    env.unwrapped.set_state(qpos, qvel)
    x_before = float(env.unwrapped.data.qpos[0])
    _, reward, *_ = env.step(action)
    velocity = (float(env.unwrapped.data.qpos[0]) - x_before) / env.unwrapped.dt
    return float(reward), velocity


def test_halfcheetah_reward_formula_at_a_known_state_for_two_targets() -> None:
    family = get_family("halfcheetah_vel")
    env = make_env(family, family.resolve(params=[0.5]), seed=0)
    env.reset(seed=0)
    qpos = env.unwrapped.init_qpos.copy()
    qvel = np.zeros(env.unwrapped.model.nv)
    qvel[0] = 1.7  # moving forward
    action = np.array([0.5, -0.2, 0.1, 0.3, -0.4, 0.25])
    rewards, velocities = [], []
    for target in (0.5, 2.5):
        assert env.set_task(family.resolve(params=[target])) is False  # a new target needs no reset
        reward, velocity = _step_from_state(env, qpos, qvel, action)
        assert reward == pytest.approx(-abs(velocity - target) - 0.05 * float(np.sum(action**2)), abs=1e-9)
        rewards.append(reward)
        velocities.append(velocity)
    assert velocities[0] == pytest.approx(velocities[1], abs=1e-12)  # same state, same action, same physics
    assert velocities[0] > 1.0
    assert rewards[0] != pytest.approx(rewards[1])


def test_halfcheetah_task_switch_is_live_and_episodes_last_200_steps() -> None:
    family = get_family("halfcheetah_vel")
    env = make_env(family, family.tasks()[0], seed=0)
    inner = env.unwrapped
    env.reset()
    for _ in range(10):
        env.step(env.action_space.sample())
    assert env.set_task(family.tasks()[1]) is False
    assert env.unwrapped is inner and env.elapsed_steps == 10
    _, _, _, _, info = env.step(env.action_space.sample())  # no reset needed
    assert info["task_id"] == family.tasks()[1].task_id and info["target_velocity"] == family.tasks()[1].params[0]
    assert info[TASK_VELOCITY] == info["x_velocity"]
    truncated = False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not terminated
    assert env.elapsed_steps == 200
    with pytest.raises(RuntimeError, match="reset"):
        env.step(env.action_space.sample())


def test_humanoid_reward_is_velocity_along_the_direction_plus_alive_minus_control() -> None:
    family = get_family("humanoid_dir")
    env = make_env(family, family.get_task("dir_000"), seed=0)
    env.reset(seed=0)
    state = (env.unwrapped.data.qpos.copy(), env.unwrapped.data.qvel.copy())
    action = np.full(env.action_space.shape, 0.1)
    rewards = {}
    for task_id in ("dir_000", "dir_090", "dir_180"):
        env.set_task(family.get_task(task_id))
        env.unwrapped.set_state(*state)
        _, reward, _, _, info = env.step(action)
        direction = family.get_task(task_id).params
        along = info["x_velocity"] * direction[0] + info["y_velocity"] * direction[1]
        assert reward == pytest.approx(along + info["reward_survive"] + info["reward_ctrl"], abs=1e-9)
        assert info[TASK_VELOCITY] == pytest.approx(along, abs=1e-12)  # what evaluation reports per direction
        rewards[task_id] = reward
    alive_minus_ctrl = rewards["dir_000"] + rewards["dir_180"]  # the velocity terms cancel
    assert alive_minus_ctrl / 2 == pytest.approx(info["reward_survive"] + info["reward_ctrl"], abs=1e-9)


def test_same_seed_same_episode_other_seed_other_episode() -> None:
    def rollout(seed: int) -> np.ndarray:
        env = make_env("halfcheetah_vel", seed=seed)
        obs = [env.reset()[0]]
        for _ in range(5):
            obs.append(env.step(env.action_space.sample())[0])
        return np.stack(obs)

    np.testing.assert_array_equal(rollout(7), rollout(7))
    assert not np.allclose(rollout(7), rollout(8))


@pytest.mark.parametrize("name", ["halfcheetah_vel", "metaworld_mt50"])
def test_bad_task_is_refused_and_the_env_keeps_its_task(name: str) -> None:
    env = make_env(name, seed=0)
    env.reset()
    before = env.task
    with pytest.raises(DescriptorError):
        env.set_task(Task("vel_1.000", np.array([1.0, 2.0])))
    with pytest.raises(DescriptorError):
        env.set_task(Task(before.task_id, np.full(env.family.param_dim, np.nan)))
    if name == "metaworld_mt50":
        with pytest.raises(DescriptorError, match="unknown task id"):
            env.set_task(Task("open-the-fridge-v3", before.params))
    assert env.task is before
    env.step(env.action_space.sample())  # still running, no reset needed


@pytest.mark.parametrize("name", ["halfcheetah_vel", "humanoid_dir", "metaworld_mt50"])
def test_joints_for_joint_state(name: str) -> None:
    env = make_env(name, seed=0)
    env.reset()
    names, positions, velocities = env.joint_names(), env.joint_positions(), env.joint_velocities()
    assert len(names) == len(positions) == len(velocities) > 0 and len(set(names)) == len(names)
    assert positions.dtype == np.float64 and np.all(np.isfinite(positions))
    model, data = env.unwrapped.model, env.unwrapped.data
    first = model.joint(names[-1])
    assert positions[-1] == data.qpos[first.qposadr[0]]
    if name == "halfcheetah_vel":
        assert names == ["rootx", "rootz", "rooty", "bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"]
    if name == "metaworld_mt50":
        assert names[:7] == [f"right_j{i}" for i in range(7)]


def test_make_env_defaults_to_the_first_training_task_and_refuses_unknown_families() -> None:
    env = make_env("humanoid_dir")
    assert env.task.task_id == get_family("humanoid_dir").tasks()[0].task_id
    with pytest.raises(DescriptorError, match="unknown task family"):
        make_env("ant_goal")


def test_a_family_whose_environment_class_cannot_load_is_refused_by_name() -> None:
    from pacman_ros.tasks.halfcheetah_vel import HalfCheetahVelFamily

    class Unbuildable(HalfCheetahVelFamily):
        env_class = "pacman_ros.sim.no_such_module:Env"

    with pytest.raises(DescriptorError, match=r"'halfcheetah_vel': its environment class 'pacman_ros.sim.no_such"):
        make_env(Unbuildable())


@pytest.mark.parametrize("name", ["halfcheetah_vel", "humanoid_dir", "metaworld_mt50"])
def test_simulator_faults_end_the_episode_with_a_reason_every_time(name: str, tmp_path, monkeypatch) -> None:
    """MuJoCo's auto-reset clears its warning counter and counts again (1 -> 1): a repeat fault is still seen."""
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its warnings to MUJOCO_LOG.TXT in the working directory
    env = make_env(name, seed=0)
    zero = np.zeros(env.action_space.shape)
    env.reset()
    for _ in range(3):
        assert "fault" not in env.step(zero)[4]  # a healthy step carries no fault
    for _ in range(2):  # the same fault in two episodes running
        env.unwrapped.data.qvel[:] = np.nan
        _, _, _, truncated, info = env.step(zero)
        assert truncated and "qvel" in info["fault"] and "mjWARN_BADQVEL" in info["fault"]
        with pytest.raises(RuntimeError, match="reset"):
            env.step(zero)
        env.reset()
    nan_action = zero.copy()
    nan_action[0] = np.nan  # the Gymnasium families turn it into a NaN reward, Meta-World into a bad qacc
    _, _, _, truncated, info = env.step(nan_action)
    assert truncated and info["fault"].startswith("simulator")
    env.close()
