"""Observation terms without ROS or a simulator: projected gravity, the last action, the task mid-vector, joint
positions relative to the default pose, histories in either order, clips; the stateful builder and the pure
path giving the same vectors; and every bad layout refused in one line naming the key. Messages are stand-ins
built with SimpleNamespace: the terms read messages by attribute, as they read sensor_msgs' own."""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace as NS

import numpy as np
import pytest
import yaml

from pacman_ros.robot.config import parse_robot
from pacman_ros.robot.layout import LayoutError, MissingValueError, SampleError
from pacman_ros.robot.terms import (
    NEWEST_FIRST,
    ObservationBuilder,
    TermInputError,
    observation,
    parse_observation,
    projected_gravity,
    read_frame,
)


def quat(axis: np.ndarray, angle: float) -> NS:
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    x, y, z = axis * math.sin(angle / 2)
    return NS(x=x, y=y, z=z, w=math.cos(angle / 2))


def vec(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> NS:
    return NS(x=x, y=y, z=z)


def imu(q: NS, rate: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> NS:
    return NS(orientation=q, angular_velocity=vec(*rate), linear_acceleration=vec(z=9.81))


def odom(q: NS, linear: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> NS:
    pose = NS(pose=NS(position=vec(), orientation=q))
    return NS(pose=pose, twist=NS(twist=NS(linear=vec(*linear), angular=vec())))


def joints(names: list[str], position: list[float], velocity: list[float] | None = None) -> NS:
    return NS(name=names, position=position, velocity=velocity or [0.0] * len(names), effort=[])


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula: the base-to-world rotation, independent of the quaternion algebra under test."""
    k = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * cross + (1 - math.cos(angle)) * cross @ cross


LEVEL = quat(np.array([0.0, 0.0, 1.0]), 0.0)


def test_projected_gravity_is_gravity_in_the_base_frame() -> None:
    np.testing.assert_allclose(projected_gravity(LEVEL), [0.0, 0.0, -1.0], atol=1e-15)
    rng = np.random.default_rng(7)
    for _ in range(200):
        axis, angle = rng.normal(size=3), rng.uniform(-math.pi, math.pi)
        expected = rotation(axis, angle).T @ np.array([0.0, 0.0, -1.0])
        g = projected_gravity(quat(axis, angle))
        np.testing.assert_allclose(g, expected, rtol=0, atol=1e-12)
        assert np.linalg.norm(g) == pytest.approx(1.0, abs=1e-12)
    q = quat(np.array([1.0, 2.0, 0.5]), 0.7)
    scaled = NS(x=3 * q.x, y=3 * q.y, z=3 * q.z, w=3 * q.w)  # not unit: normalised first
    np.testing.assert_allclose(projected_gravity(scaled), projected_gravity(q), atol=1e-15)
    # A quarter turn about +x (rolled left): gravity along the base's -y; about +y (pitched nose down): along +x.
    np.testing.assert_allclose(projected_gravity(quat(np.array([1.0, 0, 0]), math.pi / 2)), [0, -1, 0], atol=1e-15)
    np.testing.assert_allclose(projected_gravity(quat(np.array([0, 1.0, 0]), math.pi / 2)), [1, 0, 0], atol=1e-15)
    with pytest.raises(SampleError, match="is not a rotation"):
        projected_gravity(NS(x=0.0, y=0.0, z=0.0, w=0.0))


def test_projected_gravity_from_an_imu_or_an_odometry() -> None:
    terms = parse_observation(
        {"slices": ["g_imu", "g_odom"],
         "g_imu": {"type": "imu", "topic": "imu", "term": "projected_gravity"},
         "g_odom": {"type": "odometry", "topic": "odom", "term": "projected_gravity", "scale": [1, 1, 2]}},
        action_dim=2, param_dim=0,
    )  # fmt: skip
    q = quat(np.array([0.3, -1.0, 0.2]), 0.4)
    frame = read_frame(terms, {"imu": imu(q), "odom": odom(q)})
    np.testing.assert_allclose(frame["g_imu"], projected_gravity(q), atol=1e-15)
    np.testing.assert_allclose(frame["g_odom"], projected_gravity(q) * [1, 1, 2], atol=1e-15)
    assert terms.topics == {"imu": "imu", "odom": "odometry"} and terms.size == 6


POSE = {"fl_hip": 0.1, "fl_knee": -0.8, "fr_hip": -0.1, "fr_knee": -0.8}
POLICY = ["fl_hip", "fr_hip", "fl_knee", "fr_knee"]  # hips, then knees


def locomotion(**overrides: dict) -> dict:
    """A small locomotion observation: angular velocity, the command mid-vector, joints relative to the default
    pose, joint velocities, the last action."""
    spec = {
        "slices": ["ang_vel", "command", "joint_pos", "joint_vel", "actions"],
        "ang_vel": {"type": "imu", "topic": "imu", "fields": ["angular_velocity.x", "angular_velocity.y",
                                                              "angular_velocity.z"], "scale": 0.25},
        "command": {"type": "task", "scale": [2.0, 2.0, 0.25]},
        "joint_pos": {"type": "joint_state", "topic": "joint_states", "field": "position", "joints": POLICY,
                      "offset": "default_pose"},
        "joint_vel": {"type": "joint_state", "topic": "joint_states", "field": "velocity", "joints": POLICY,
                      "scale": 0.05},
        "actions": {"type": "last_action"},
    }  # fmt: skip
    for name, keys in overrides.items():
        spec[name] = {**spec[name], **keys} if isinstance(spec.get(name), dict) else keys
    return spec


def messages(k: int) -> dict:
    """Robot messages at step ``k`` (joint_state_broadcaster's own order, not the policy's)."""
    names = ["fr_knee", "fl_hip", "fr_hip", "fl_knee"]
    position = [POSE[n] + 0.01 * (k + 1) * (i + 1) for i, n in enumerate(names)]
    velocity = [0.5 * k - i for i in range(4)]
    return {"imu": imu(LEVEL, (0.1 * k, -0.2, 4.0)), "joint_states": joints(names, position, velocity)}


def test_task_and_last_action_mid_vector_and_joints_relative_to_the_default_pose() -> None:
    terms = parse_observation(locomotion(), action_dim=4, param_dim=3, default_pose=POSE)
    assert terms.size == 3 + 3 + 4 + 4 + 4
    obs = read_frame(terms, messages(2), task=[1.0, -0.5, 2.0], last_action=[0.1, 0.2, 0.3, 0.4])
    np.testing.assert_allclose(obs["ang_vel"], [0.05, -0.05, 1.0])
    np.testing.assert_allclose(obs["command"], [2.0, -1.0, 0.5])
    # fl_hip is index 1 of the message (0.03 * 2), fr_hip 2 (0.03 * 3), fl_knee 3, fr_knee 0: by name.
    np.testing.assert_allclose(obs["joint_pos"], [0.06, 0.09, 0.12, 0.03], atol=1e-15)
    np.testing.assert_allclose(obs["joint_vel"], 0.05 * np.array([0.0, -1.0, -2.0, 1.0]))
    np.testing.assert_array_equal(obs["actions"], [0.1, 0.2, 0.3, 0.4])
    builder = ObservationBuilder(terms)
    vector = builder.build(messages(2), [1.0, -0.5, 2.0], [0.1, 0.2, 0.3, 0.4])
    np.testing.assert_array_equal(vector, np.concatenate([obs[s.name] for s in terms.slices]))
    with pytest.raises(TermInputError, match="expected 3 finite values for the task parameters"):
        builder.build(messages(2), [1.0, 2.0], None)
    with pytest.raises(SampleError, match="imu: no message yet"):
        builder.build({"joint_states": messages(0)["joint_states"]}, [0.0] * 3)
    with pytest.raises(MissingValueError, match=r"no joint fr_hip, fl_knee, fr_knee in the JointState"):
        builder.build({**messages(0), "joint_states": joints(["fl_hip"], [0.0])}, [0.0] * 3)


def test_the_builder_records_the_action_sent_and_a_reset_zeroes_it() -> None:
    terms = parse_observation(locomotion(), action_dim=4, param_dim=3, default_pose=POSE)
    builder = ObservationBuilder(terms)
    task = [0.5, 0.0, 0.0]
    np.testing.assert_array_equal(builder.build(messages(0), task)[-4:], [0.0] * 4)  # nothing sent yet
    builder.record_action([0.4, -0.3, 0.2, -0.1])
    np.testing.assert_array_equal(builder.build(messages(1), task)[-4:], [0.4, -0.3, 0.2, -0.1])
    builder.reset()
    np.testing.assert_array_equal(builder.build(messages(2), task)[-4:], [0.0] * 4)
    with pytest.raises(TermInputError, match="expected 4 finite values for the last action"):
        builder.record_action([math.nan, 0.0, 0.0, 0.0])


def test_a_slice_history_fills_with_the_first_frame_and_keeps_its_order() -> None:
    spec = {"slices": ["a", "b"],
            "a": {"type": "last_action", "history": 3},
            "b": {"type": "last_action", "history": 3, "order": "newest_first"}}  # fmt: skip
    terms = parse_observation(spec, action_dim=1, param_dim=0)
    builder = ObservationBuilder(terms)
    got = [builder.build({}, last_action=[k]).tolist() for k in (1.0, 2.0, 3.0, 4.0)]
    assert got == [
        [1, 1, 1, 1, 1, 1],
        [1, 1, 2, 2, 1, 1],
        [1, 2, 3, 3, 2, 1],
        [2, 3, 4, 4, 3, 2],
    ]
    builder.reset()  # an episode's start: the first frame fills the history again
    assert builder.build({}, last_action=[9.0]).tolist() == [9] * 6


def test_a_whole_observation_history_stacks_whole_frames() -> None:
    spec = {"slices": ["a", "t"], "history": 2, "order": NEWEST_FIRST,
            "a": {"type": "last_action"}, "t": {"type": "task", "scale": 10.0}}  # fmt: skip
    terms = parse_observation(spec, action_dim=2, param_dim=1)
    assert terms.size == 6 and terms.sizes() == "a 2, t 1; times a history of 2"
    builder = ObservationBuilder(terms)
    assert builder.build({}, [0.1], [1.0, 2.0]).tolist() == pytest.approx([1, 2, 1, 1, 2, 1])
    assert builder.build({}, [0.2], [3.0, 4.0]).tolist() == pytest.approx([3, 4, 2, 1, 2, 1])  # newest frame first


def test_a_clip_per_slice_bounds_the_scaled_values() -> None:
    spec = locomotion(joint_vel={"clip": [-0.05, 0.05]}, command={"clip": [[-1, -1, -0.1], [1, 1, 0.1]]})
    terms = parse_observation(spec, action_dim=4, param_dim=3, default_pose=POSE)
    frame = read_frame(terms, messages(8), task=[1.0, -0.2, 2.0], last_action=[0.0] * 4)
    np.testing.assert_allclose(frame["joint_vel"], [0.05, 0.05, 0.05, 0.05])  # 0.05 * (3, 2, 1, 4), clipped
    np.testing.assert_allclose(frame["command"], [1.0, -0.4, 0.1])


def test_the_builder_and_the_pure_path_give_the_same_vectors_over_a_trajectory() -> None:
    """What a training environment calls (read_frame on its own state, then observation over the frames since
    its reset) and what the bridge calls (the builder) agree to 1e-12, resets and histories included."""
    spec = locomotion(ang_vel={"history": 3}, joint_pos={"history": 2, "order": "newest_first"},
                      actions={"history": 4})  # fmt: skip
    spec["history"] = 2  # and a whole-observation history on top
    terms = parse_observation(spec, action_dim=4, param_dim=3, default_pose=POSE)
    assert terms.horizon == 5 and terms.size == 2 * (9 + 3 + 8 + 4 + 16)
    rng = np.random.default_rng(3)
    builder, since_reset = ObservationBuilder(terms), []
    for k in range(60):
        if k in (17, 41):  # the env's episode ends; the bridge's reset() at the same step
            builder.reset()
            since_reset = []
        task, action = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 4)
        frame = read_frame(terms, messages(k), task, action)
        since_reset.append(frame)
        np.testing.assert_allclose(builder.build(messages(k), task, action), observation(terms, since_reset),
                                   rtol=0, atol=1e-12)  # fmt: skip


def test_the_history_carries_across_anything_but_a_reset() -> None:
    """A member switch changes the actions, never the builder: the frames before it stay in the history."""
    terms = parse_observation({"slices": ["a"], "a": {"type": "last_action", "history": 3}}, action_dim=1, param_dim=0)
    builder = ObservationBuilder(terms)
    builder.build({}, last_action=[1.0])  # member 0
    builder.build({}, last_action=[2.0])
    assert builder.build({}, last_action=[-5.0]).tolist() == [1, 2, -5]  # member 1's first action


JS = {"type": "joint_state", "topic": "joint_states", "field": "position", "joints": ["fl_hip"]}
BAD = {
    "history-0": ({"a": {"type": "last_action", "history": 0}}, 1, None, r"observation.a.history is 0"),
    "history-bool": ({"a": {"type": "last_action", "history": True}}, 1, None, r"observation.a.history is True"),
    "order": ({"a": {"type": "last_action", "order": "random"}}, 1, None, r"observation.a.order is 'random'"),
    "task-without-params": (
        {"cmd": {"type": "task"}}, 0, None, r"observation.cmd.type is task, but the committee's family has no task"
    ),
    "task-with-topic": ({"cmd": {"type": "task", "topic": "x"}}, 1, None, r"observation.cmd.topic: a task slice"),
    "gravity-from-twist": (
        {"g": {"type": "twist", "topic": "cmd_vel", "term": "projected_gravity"}}, 1, None,
        r"observation.g.term: projected_gravity needs an orientation \(type imu or odometry\), but a "
        r"geometry_msgs/msg/Twist has no orientation",
    ),
    "gravity-from-joint-state": (
        {"g": {"type": "joint_state", "topic": "js", "term": "projected_gravity"}}, 1, None,
        r"observation.g.term: projected_gravity needs an orientation .* sensor_msgs/msg/JointState has no orientation",
    ),
    "gravity-with-fields": (
        {"g": {"type": "imu", "topic": "imu", "term": "projected_gravity", "fields": ["orientation.x"]}}, 1, None,
        r"observation.g.fields: a projected_gravity slice reads the orientation",
    ),
    "unknown-term": ({"g": {"type": "imu", "topic": "imu", "term": "gravity"}}, 1, None, r"observation.g.term is"),
    "clip-low-above-high": ({"a": {"type": "last_action", "clip": [1.0, -1.0]}}, 1, None,
                            r"observation.a.clip: low 1.0 is above high -1.0"),
    "clip-shape": ({"a": {"type": "last_action", "clip": 1.0}}, 1, None, r"observation.a.clip: expected \[low, high\]"),
    "default-pose-missing": ({"q": {**JS, "offset": "default_pose"}}, 1, None,
                             r"observation.q.offset is default_pose, but the file gives no default_pose"),
    "default-pose-lacks-joint": ({"q": {**JS, "offset": "default_pose"}}, 1, {"fr_hip": 0.0},
                                 r"observation.q.offset: default_pose has no joint fl_hip"),
    "default-pose-on-velocity": ({"q": {**JS, "field": "velocity", "offset": "default_pose"}}, 1, {"fl_hip": 0.0},
                                 r"observation.q.offset: default_pose applies to a joint_state slice of field "
                                 r"position"),
    "unknown-key": ({"a": {"type": "last_action", "hisotry": 2}}, 1, None, r"observation.a.hisotry: no such key"),
    "one-topic-two-types": (
        {"a": {"type": "imu", "topic": "x", "term": "projected_gravity"},
         "b": {"type": "odometry", "topic": "x", "term": "projected_gravity"}}, 1, None,
        r"'x' is read as odometry but observation.a reads it as imu",
    ),
}  # fmt: skip


@pytest.mark.parametrize(("slices", "param_dim", "pose", "refusal"), list(BAD.values()), ids=list(BAD))
def test_a_bad_term_is_refused_in_one_line_naming_the_key(slices: dict, param_dim: int, pose, refusal: str) -> None:
    with pytest.raises(LayoutError, match=refusal) as caught:
        parse_observation({"slices": list(slices), **slices}, action_dim=1, param_dim=param_dim, default_pose=pose)
    assert "\n" not in str(caught.value)


def test_a_whole_observation_history_of_zero_is_refused() -> None:
    with pytest.raises(LayoutError, match=r"observation.history is 0"):
        parse_observation({"slices": ["a"], "history": 0, "a": {"type": "last_action"}}, action_dim=1, param_dim=0)


DOC = Path(__file__).resolve().parents[2] / "docs" / "robot.md"


def test_the_isaac_lab_locomotion_example_of_the_docs_is_48_values_term_by_term() -> None:
    block = re.search(r"<!-- isaac-lab-locomotion:.*?-->\n```yaml\n(.*?)```", DOC.read_text(), re.S)
    assert block, "docs/robot.md has the Isaac Lab example"
    section = yaml.safe_load(block.group(1))["pacman_robot_bridge"]["ros__parameters"]
    robot = parse_robot(section, obs_dim=48, action_dim=12, param_dim=3)
    terms = robot.observation
    assert terms.sizes() == (
        "base_lin_vel 3, base_ang_vel 3, projected_gravity 3, velocity_commands 3, joint_pos 12, joint_vel 12, "
        "actions 12"
    )
    policy, controller = robot.command.order, robot.command.joints
    assert policy[:4] == ("FL_hip_joint", "FR_hip_joint", "RL_hip_joint", "RR_hip_joint")
    assert controller[:3] == ("FL_hip_joint", "FL_thigh_joint", "FL_calf_joint")
    # A level robot standing in its default pose, still, commanded 0.5 m/s forward, after an action of its own.
    names = list(reversed(controller))  # the broadcaster's order is neither
    pose = section["default_pose"]
    msgs = {
        "odom": odom(LEVEL, (0.4, 0.0, 0.0)),
        "imu/data": imu(LEVEL, (0.0, 0.0, 0.1)),
        "joint_states": joints(names, [pose[n] for n in names]),
    }
    action = np.arange(12) / 10.0
    obs = ObservationBuilder(terms).build(msgs, [0.5, 0.0, 0.0], action)
    assert obs.shape == (48,)
    np.testing.assert_allclose(obs[:12], [0.4, 0, 0, 0, 0, 0.1, 0, 0, -1, 0.5, 0, 0], atol=1e-15)
    np.testing.assert_allclose(obs[12:36], 0.0, atol=1e-15)  # in the default pose, still
    np.testing.assert_array_equal(obs[36:], action)
    # Action value i is joint policy[i]: its target is its default plus a quarter of it, wherever the controller
    # keeps it.
    target = robot.command.target(action)
    for i, joint in enumerate(policy):
        assert target[controller.index(joint)] == pytest.approx(pose[joint] + 0.25 * action[i])
    assert robot.safe.kind == "hold_position" and robot.safe.ramp_s == 2.0
