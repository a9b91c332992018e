"""The example family plugin examples/ant_velocity: the Ant-v5 on position targets, observed as the robot bridge
observes it, and the committee shipped for it.

The plugin is installed the way tests/tasks/test_family_plugin.py installs examples/reacher_target
(harness/examples.py: ``pip install -e`` offline with ``--no-build-isolation``, under a lock, since test runs share
the venv, only when it is not already installed from this checkout); it stays installed, as for a user (``pip
uninstall pacman-ant-velocity``). The family is then loaded through the registry by its entry-point name, as every
tool and node loads it.

What is checked, without DDS:

- one module owns the terms: the environment's observations along a recorded trajectory (resets and a live task
  switch included) equal those of a fresh ``ObservationBuilder`` parsed from the params file's bridge section and
  fed the same message-like objects, and those of a builder fed the real sensor_msgs/nav_msgs messages of the Ant
  stand-in robot's own code (tests/robot/ant_standin.py, its node built but never spun), stepped with the commands
  the bridge would send: the stand-in's physics and the environment's are the same, to 1e-9;
- the policy's joint order is not the robot's, and an action distinct per joint reaches its own joint;
- a reset fills the history with the first frame;
- the shipped committee loads, and its members' sizes are the family's.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from harness.examples import install_example
from harness.graph import REPO

EXAMPLE = REPO / "examples" / "ant_velocity"
PARAMS = EXAMPLE / "ant_robot.yaml"
COMMITTEE = EXAMPLE / "committee"
FAMILY = "ant_velocity"
MJCF_JOINTS = ["hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3", "hip_4", "ankle_4"]
HIPS_THEN_ANKLES = MJCF_JOINTS[0::2] + MJCF_JOINTS[1::2]
DEFAULT_POSE = dict(zip(MJCF_JOINTS, [0.0, 1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0], strict=True))  # ant.xml init_qpos
FRAME = 34
SLICES = {  # the layout of one frame, term by term
    "base_lin_vel": 3,
    "base_ang_vel": 3,
    "projected_gravity": 3,
    "velocity_command": 1,
    "joint_pos": 8,
    "joint_vel": 8,
    "actions": 8,
}
MAX_MEMBER_BYTES = 2 * 1024 * 1024  # tests/test_tracked_files.py: no tracked file over 2 MB outside committees/
ATOL = 1e-9


@pytest.fixture(scope="module")
def family() -> Any:
    """``pip install -e examples/ant_velocity`` (offline, once per venv), then the family from the registry."""
    install_example(EXAMPLE)
    from pacman_ros.tasks import registry

    return registry.get_family(FAMILY)


@pytest.fixture(scope="module")
def robot(family: Any) -> Any:
    """The params file's bridge section, parsed as the bridge parses it, for the family's sizes."""
    import yaml

    from pacman_ros.robot.config import parse_robot

    section = yaml.safe_load(PARAMS.read_text())["pacman_robot_bridge"]["ros__parameters"]
    return parse_robot(section, obs_dim=family.obs_dim, action_dim=family.action_dim, param_dim=family.param_dim)


def builder_for(robot: Any) -> Any:
    from pacman_ros.robot.terms import ObservationBuilder

    return ObservationBuilder(robot.observation)


def make(family: Any, task_id: str = "vel_0.500", seed: int = 0) -> Any:
    from pacman_ros.sim.env import make_env

    return make_env(family, family.resolve(task_id=task_id), seed=seed)


def test_the_family_has_the_files_sizes_and_the_stand_ins_period(family: Any, robot: Any) -> None:
    from pacman_ros.robot.command import POSITION
    from pacman_ros.robot.safe import HOLD_POSITION

    assert (family.param_dim, family.action_dim, family.max_episode_steps) == (1, 8, 200)
    assert family.control_period_s == 0.05 and (family.param_low, family.param_high) == (0.0, 1.0)
    terms = robot.observation
    assert [(s.name, s.size) for s in terms.slices] == list(SLICES.items())
    assert (terms.frame_size, terms.history, terms.order) == (FRAME, 3, "oldest_first")
    assert terms.size == family.obs_dim == 3 * FRAME
    assert robot.command.mode == POSITION and robot.command.controller == "position_controller"
    assert robot.safe.kind == HOLD_POSITION
    env = make(family)
    try:
        assert env.observation_space.shape == (family.obs_dim,) and env.action_space.shape == (8,)
        assert type(env).__module__ + ":" + type(env).__name__ == family.env_class
        assert env.mujoco_env.dt == family.control_period_s
        # The command's joint limits are the MJCF's joint ranges, joint by joint (by name).
        model = env.mujoco_env.model
        import mujoco

        for j, name in enumerate(robot.command.joints):
            joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            np.testing.assert_allclose(
                [robot.command.lower[j], robot.command.upper[j]], model.jnt_range[joint], rtol=0, atol=1e-12
            )
        assert robot.command.pose == DEFAULT_POSE
        np.testing.assert_array_equal(env.mujoco_env.init_qpos[7:], [DEFAULT_POSE[n] for n in MJCF_JOINTS])
    finally:
        env.close()


def test_gymnasiums_checker_accepts_the_environment(family: Any) -> None:
    from gymnasium.utils.env_checker import check_env

    env = make(family)
    try:
        check_env(env, skip_render_check=True)
    finally:
        env.close()


def record(env: Any, actions: np.ndarray, switch_at: int, switch_to: Any) -> list[dict[str, Any]]:
    """A trajectory: at each observation, the messages of that state and what the env returned."""
    obs, _ = env.reset(seed=7)
    steps = [{"obs": obs, "messages": env.mujoco_env.messages(), "task": env.task.params, "action": None}]
    for t, action in enumerate(actions):
        if t == switch_at:
            env.set_task(switch_to)
        obs, _, terminated, truncated, info = env.step(action)
        assert "fault" not in info
        steps.append({"obs": obs, "messages": env.mujoco_env.messages(), "task": env.task.params, "action": action})
        if terminated or truncated:
            obs, _ = env.reset()
            steps.append({"obs": obs, "messages": env.mujoco_env.messages(), "task": env.task.params, "action": None})
    return steps


def test_the_envs_observation_is_the_bridges_builder_fed_the_same_messages(family: Any, robot: Any) -> None:
    """One module owns the terms: a trajectory recorded from the env (a reset and a live task switch in it) replays
    through a fresh builder of the params file, message by message, to the same vectors."""
    env = make(family, "vel_0.500", seed=3)
    rng = np.random.default_rng(0)
    try:
        steps = record(env, rng.uniform(-1, 1, (260, 8)), 120, family.resolve(params=[0.9]))
    finally:
        env.close()
    assert sum(s["action"] is None for s in steps) == 2  # the first reset and the one after 200 steps
    builder = builder_for(robot)
    for s in steps:
        if s["action"] is None:
            builder.reset()
        else:
            builder.record_action(s["action"])
        built = builder.build(s["messages"], task=s["task"])
        np.testing.assert_allclose(built, s["obs"], rtol=0, atol=ATOL)
    # The command sits mid-vector: the newest frame's 10th value is the task, 0.5 before the switch, 0.9 after.
    commands = [s["obs"][2 * FRAME + 9] for s in steps]
    assert commands[0] == 0.5 and commands[121] == 0.9


@pytest.fixture(scope="module")
def standin() -> Iterator[Any]:
    """The Ant stand-in robot's node (tests/robot/ant_standin.py), built in this process and never spun: its own
    tick (the PD at every physics substep, then mj_forward) and its own messages, driven by direct calls."""
    rclpy = pytest.importorskip("rclpy")
    from tests.robot.ant_standin import AntStandin

    owned = not rclpy.ok()
    if owned:
        rclpy.init()
    node = AntStandin()
    try:
        yield node
    finally:
        node.close()
        node.destroy_node()
        if owned:
            rclpy.shutdown()


def test_the_stand_ins_physics_and_messages_give_the_envs_observations(family: Any, robot: Any, standin: Any) -> None:
    """The stand-in robot stepped with the commands the bridge sends (the file's mapping of each action) from the
    env's start: a builder fed its real JointState, Imu and Odometry messages gives the env's observations."""
    import mujoco
    from std_msgs.msg import Float64MultiArray

    assert list(standin.controller.joints) == list(robot.command.joints) == MJCF_JOINTS
    env = make(family, "vel_0.300", seed=5)
    rng = np.random.default_rng(2)
    builder = builder_for(robot)
    try:
        obs, _ = env.reset()
        ant = env.mujoco_env
        standin.data.qpos[:] = ant.data.qpos
        standin.data.qvel[:] = ant.data.qvel
        mujoco.mj_forward(standin.model, standin.data)
        mujoco.mj_rnePostConstraint(standin.model, standin.data)
        joints, imu, odom = standin.messages()
        messages = {"joint_states": joints, "imu": imu, "odom": odom}
        np.testing.assert_allclose(builder.build(messages, task=env.task.params), obs, rtol=0, atol=ATOL)
        for _ in range(100):
            action = rng.uniform(-1, 1, 8)
            standin.on_command(Float64MultiArray(data=robot.command.command(action).tolist()))
            standin.tick()
            obs, _, terminated, truncated, _ = env.step(action)
            assert not (terminated or truncated)
            np.testing.assert_allclose(standin.targets, ant.targets, rtol=0, atol=0)
            joints, imu, odom = standin.messages()
            builder.record_action(action)
            built = builder.build({"joint_states": joints, "imu": imu, "odom": odom}, task=env.task.params)
            np.testing.assert_allclose(built, obs, rtol=0, atol=ATOL)
            # The plugin's message-like objects carry the stand-in's values, the acceleration included.
            mine = ant.messages()
            np.testing.assert_allclose(mine["joint_states"].effort, joints.effort, rtol=0, atol=ATOL)
            acc = mine["imu"].linear_acceleration
            np.testing.assert_allclose(
                [acc.x, acc.y, acc.z],
                [imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z],
                rtol=0,
                atol=ATOL,
            )
        assert abs(ant.data.qpos[0] - standin.data.qpos[0]) < ATOL and ant.data.qpos[2] > 0.3  # moved, standing
    finally:
        env.close()


def test_the_policy_order_is_not_the_robots_and_each_joint_gets_its_own_target(family: Any, robot: Any) -> None:
    """An action distinct per joint (policy order: hips, then ankles) reaches the joint it names, in the MJCF."""
    command = robot.command
    assert list(command.policy_joints) == HIPS_THEN_ANKLES != list(command.joints) == MJCF_JOINTS
    joint_pos = next(s for s in robot.observation.slices if s.name == "joint_pos")
    assert list(joint_pos.values) == HIPS_THEN_ANKLES
    # One target per joint, inside its range, at least 0.1 rad from every other, and one action value per joint.
    targets = {"hip_1": 0.1, "hip_2": -0.2, "hip_3": 0.3, "hip_4": -0.4,
               "ankle_1": 0.75, "ankle_2": -0.85, "ankle_3": -1.15, "ankle_4": 1.05}  # fmt: skip
    scale = 0.5
    action = np.array([(targets[j] - DEFAULT_POSE[j]) / scale for j in HIPS_THEN_ANKLES])
    assert np.all(np.abs(action) <= 1.0) and len(set(action.round(6))) == 8
    env = make(family, "vel_0.000", seed=1)
    try:
        env.reset()
        ant = env.mujoco_env
        for _ in range(40):  # 2 s of robot time
            obs, _, terminated, truncated, _ = env.step(action)
            assert not (terminated or truncated)
        by_name = dict(zip(ant.names, ant.targets, strict=True))
        assert ant.names == MJCF_JOINTS
        for joint, target in targets.items():
            assert by_name[joint] == pytest.approx(target, abs=1e-12), joint
        joints = ant.messages()["joint_states"]
        measured = dict(zip(joints.name, joints.position, strict=True))
        for joint, target in targets.items():
            assert measured[joint] == pytest.approx(target, abs=0.05), (joint, measured)
        # The observation says the same in the policy's order: q - q_default, and the last action.
        newest = obs[2 * FRAME :]
        offsets = np.array([targets[j] - DEFAULT_POSE[j] for j in HIPS_THEN_ANKLES])
        np.testing.assert_allclose(newest[10:18], offsets, rtol=0, atol=0.05)
        np.testing.assert_array_equal(newest[26:34], action)
    finally:
        env.close()


def test_a_reset_fills_the_history_with_the_first_frame(family: Any) -> None:
    env = make(family, "vel_0.250", seed=4)
    try:
        for seed in (0, 1):
            obs, _ = env.reset(seed=seed)
            frames = obs.reshape(3, FRAME)
            np.testing.assert_array_equal(frames[0], frames[1])
            np.testing.assert_array_equal(frames[1], frames[2])
            assert frames[2][9] == 0.25 and not frames[2][26:].any()  # the command; the last action is zero
            first = frames[2].copy()
            action = np.linspace(-0.5, 0.5, 8)
            obs, *_ = env.step(action)
            frames = obs.reshape(3, FRAME)
            np.testing.assert_array_equal(frames[0], first)
            np.testing.assert_array_equal(frames[1], first)  # oldest first: t-2 and t-1 are still the first frame
            assert not np.array_equal(frames[2], first) and np.array_equal(frames[2][26:], action)
            obs, *_ = env.step(-action)
            frames = obs.reshape(3, FRAME)
            np.testing.assert_array_equal(frames[0], first)
            np.testing.assert_array_equal(frames[2][26:], -action)
    finally:
        env.close()


def test_a_snapshot_restores_the_history_and_the_targets(family: Any) -> None:
    """The trainer's exact resume: the held targets and the frames since the reset come back with the physics."""
    env, other = make(family, seed=0), make(family, seed=9)
    rng = np.random.default_rng(3)
    try:
        env.reset()
        other.reset()
        for _ in range(5):
            env.step(rng.uniform(-1, 1, 8))
        fields, state = env.snapshot()
        other.restore(json.loads(json.dumps(fields)), state)
        for _ in range(5):
            action = rng.uniform(-1, 1, 8)
            a, b = env.step(action), other.step(action)
            np.testing.assert_array_equal(a[0], b[0])
            assert a[1] == b[1]
    finally:
        env.close()
        other.close()


def test_the_reward_tracks_the_target_velocity_and_a_nan_action_is_a_fault(family: Any) -> None:
    env = make(family, "vel_0.400", seed=2)
    try:
        env.reset()
        action = np.full(8, 0.2)
        _, reward, _, _, info = env.step(action)
        expected = -abs(info["x_velocity"] - 0.4) - 0.05 * float(action @ action) + 1.0
        assert reward == pytest.approx(expected, abs=1e-12) and info["task_velocity"] == info["x_velocity"]
        _, reward, _, truncated, info = env.step(np.full(8, np.nan))
        assert truncated and "fault" in info
    finally:
        env.close()


def test_the_shipped_committee_loads_and_its_members_are_the_familys_size(family: Any) -> None:
    from pacman_ros.committee.directory import checkpoint_path
    from pacman_ros.committee.manifest import load_manifest
    from pacman_ros.policy.inference import load_committee_members

    manifest = load_manifest(COMMITTEE)
    assert manifest.family == FAMILY and manifest.k == 2 and manifest.control_period_s == family.control_period_s
    for member in manifest.members:
        path = checkpoint_path(COMMITTEE, member)
        assert path.stat().st_size < MAX_MEMBER_BYTES, path
    _, loaded_family, policies = load_committee_members(COMMITTEE)
    assert loaded_family is family
    env = make(family, "vel_0.500", seed=0)
    try:
        obs, _ = env.reset()
        for policy in policies:
            meta = policy.meta
            assert (meta.family, meta.obs_dim, meta.act_dim, meta.param_dim) == (FAMILY, 102, 8, 1)
            action = policy.act(obs, env.task.params)
            assert action.shape == (8,) and np.all(np.abs(action) <= 1.0)
    finally:
        env.close()
