"""The robot bridge's ground without DDS: the observation's message slices, the action mapping and the input
watchdog, on real message objects (sensor_msgs, nav_msgs) and a real MuJoCo HalfCheetah."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
import yaml
from gymnasium.envs.mujoco.half_cheetah_v5 import HalfCheetahEnv
from sensor_msgs.msg import Imu, JointState

from harness.graph import REPO
from harness.standin_robot import joint_names, robot_messages
from pacman_ros.robot.command import parse_mapping
from pacman_ros.robot.config import parse_robot
from pacman_ros.robot.layout import LayoutError, MissingValueError, SampleError
from pacman_ros.robot.safe import CONSTANT, parse_safe
from pacman_ros.robot.terms import ObservationBuilder, ObservationTerms, observation, parse_observation, read_frame
from pacman_ros.robot.watchdog import HOLD, STOP, InputWatchdog, tick_command
from pacman_ros.tasks.registry import get_family

SHIPPED = REPO / "params" / "halfcheetah_vel_robot.yaml"


def shipped() -> dict:
    return yaml.safe_load(SHIPPED.read_text())["pacman_robot_bridge"]["ros__parameters"]


def terms_of(spec: dict, action_dim: int = 1, param_dim: int = 0) -> ObservationTerms:
    """``observation:`` as the bridge parses it, for a family of these sizes."""
    return parse_observation(spec, action_dim=action_dim, param_dim=param_dim)


def slices(specs: dict) -> ObservationTerms:
    """An observation of these slices, in this order."""
    return terms_of({"slices": list(specs), **specs})


def shipped_terms() -> ObservationTerms:
    family = get_family("halfcheetah_vel")
    return terms_of(shipped()["observation"], family.action_dim, family.param_dim)


def halfcheetah_run(seed: int, actions: int) -> Iterator[tuple[dict[str, Any], np.ndarray]]:
    """200 steps of a HalfCheetah under random actions: the stand-in robot's messages and the env's observation."""
    env = HalfCheetahEnv()
    obs, _ = env.reset(seed=seed)
    names = joint_names(env)
    rng = np.random.default_rng(actions)
    for _ in range(200):
        joints, odom = robot_messages(env, names)
        yield {"joint_states": joints, "odom": odom}, obs
        obs, *_ = env.step(rng.uniform(-1, 1, 6))
    env.close()


def test_the_shipped_observation_is_the_one_the_committee_was_trained_on() -> None:
    terms = shipped_terms()
    terms.check_size(get_family("halfcheetah_vel").obs_dim, "the committee's")
    for messages, obs in halfcheetah_run(seed=3, actions=0):
        built = observation(terms, [read_frame(terms, messages)])
        np.testing.assert_allclose(built, obs, rtol=0, atol=1e-12)


def test_the_shipped_file_reads_through_parse_robot_and_its_builder_builds_the_same_observation() -> None:
    """The bridge's parser and builder take the shipped file as it is: the same command, the same vectors."""
    family = get_family("halfcheetah_vel")
    robot = parse_robot(shipped(), obs_dim=family.obs_dim, action_dim=family.action_dim, param_dim=family.param_dim)
    assert robot.safe.kind == CONSTANT and robot.safe.constant.tolist() == [0.0] * 6
    assert robot.command.joints == parse_mapping(shipped()["command"]).joints and robot.command.mode == "direct"
    terms, builder = shipped_terms(), ObservationBuilder(robot.observation)
    for messages, obs in halfcheetah_run(seed=4, actions=1):
        built = builder.build(messages)
        np.testing.assert_array_equal(built, observation(terms, [read_frame(terms, messages)]))
        np.testing.assert_allclose(built, obs, rtol=0, atol=1e-12)


def test_joints_are_found_by_name_in_any_order_with_scale_and_offset() -> None:
    terms = slices(
        {"legs": {"type": "joint_state", "topic": "joint_states", "field": "velocity", "joints": ["b", "a"],
                  "scale": [2.0, 10.0], "offset": 1.0}},
    )  # fmt: skip
    msg = JointState(name=["a", "c", "b"], position=[0.0] * 3, velocity=[1.0, 5.0, 3.0])
    np.testing.assert_array_equal(terms.read("joint_states", msg)["legs"], [7.0, 11.0])


def test_a_missing_joint_a_short_field_and_a_nan_name_what_is_wrong() -> None:
    terms = slices({"legs": {"type": "joint_state", "topic": "joint_states", "field": "effort", "joints": ["a", "b"]}})
    with pytest.raises(MissingValueError, match=r"no joint b in the JointState"):
        terms.read("joint_states", JointState(name=["a"], effort=[1.0]))
    with pytest.raises(MissingValueError, match=r"2 names but 0 effort values"):
        terms.read("joint_states", JointState(name=["a", "b"]))
    with pytest.raises(SampleError, match=r"effort of b not finite"):
        terms.read("joint_states", JointState(name=["a", "b"], effort=[1.0, math.nan]))


ANGLES = ["orientation.pitch", "orientation.angle_y", "orientation.roll", "angular_velocity.y"]


def test_orientation_angles() -> None:
    terms = slices({"imu": {"type": "imu", "topic": "imu", "fields": ANGLES}})
    msg = Imu()
    theta = 2.5  # past a quarter turn: pitch folds back, the planar angle does not
    msg.orientation.w, msg.orientation.y = math.cos(theta / 2), math.sin(theta / 2)
    msg.angular_velocity.y = 0.25
    pitch, angle, roll, rate = terms.read("imu", msg)["imu"]
    assert angle == pytest.approx(theta, abs=1e-12) and pitch == pytest.approx(math.pi - theta, abs=1e-9)
    assert abs(roll) == pytest.approx(math.pi, abs=1e-9) and rate == 0.25


JS = {"type": "joint_state", "topic": "js", "field": "position", "joints": ["j", "k"]}
BAD_LAYOUTS = {
    "no-topic": ({"a": {**JS, "topic": ""}}, r"observation.a.topic: the slice names no topic"),
    "unknown-type": ({"a": {"type": "lidar", "topic": "scan"}}, r"observation.a.type is 'lidar'"),
    "unknown-field": (
        {"a": {"type": "odometry", "topic": "odom", "fields": ["pose.pose.position.q"]}},
        r"has no field pose.pose.position.q",
    ),
    "unknown-joint-field": ({"a": {**JS, "field": "torque"}}, r"observation.a.field is 'torque'"),
    "scale-size": ({"a": {**JS, "scale": [1, 2, 3]}}, r"observation.a.scale: expected 1 or 2 finite numbers"),
    "one-topic-two-types": (
        {
            "a": {"type": "twist", "topic": "x", "fields": ["linear.x"]},
            "b": {"type": "imu", "topic": "x", "fields": ["orientation.x"]},
        },
        r"'x' is read as imu but observation.a reads it as twist",
    ),
}


@pytest.mark.parametrize(("specs", "refusal"), list(BAD_LAYOUTS.values()), ids=list(BAD_LAYOUTS))
def test_a_bad_layout_is_refused_naming_the_key(specs: dict, refusal: str) -> None:
    with pytest.raises(LayoutError, match=refusal):
        slices(specs)


def test_a_size_mismatch_names_every_slice() -> None:
    observation = shipped()["observation"]
    observation["joint_velocities"]["joints"] = ["bthigh", "bshin"]
    terms = terms_of(observation, 6, 1)
    with pytest.raises(LayoutError, match=r"gives 13 values \(root_pose 2, joint_positions 6, root_velocity 3, "
                                          r"joint_velocities 2\), but the committee's observation has 17"):  # fmt: skip
        terms.check_size(17, "the committee's")


def test_the_action_mapping_scales_offsets_and_limits_each_joint() -> None:
    spec = {"controller": "arm_controller", "joints": ["a", "b"], "scale": [2.0, 0.5], "offset": [0.0, 1.0],
            "lower": -1.0, "upper": [1.0, 1.2], "safe": [0.0, 1.0]}  # fmt: skip
    mapping = parse_mapping(spec)
    assert mapping.topic == "arm_controller/commands"
    assert parse_safe(spec, mapping, ()).constant.tolist() == [0.0, 1.0]
    np.testing.assert_array_equal(mapping.command(np.array([0.25, 1.0])), [0.5, 1.2])
    np.testing.assert_array_equal(mapping.command(np.array([-3.0, -1.0])), [-1.0, 0.5])
    with pytest.raises(ValueError, match="expected 2 finite action values"):
        mapping.command(np.array([math.nan, 0.0]))
    with pytest.raises(LayoutError, match="command.joints names 2 joints"):
        mapping.check_size(6, "the committee's")
    trajectory = parse_mapping({"type": "joint_trajectory", "controller": "jtc", "joints": ["a"]})
    assert trajectory.topic == "jtc/joint_trajectory" and trajectory.trajectory_field == "positions"


@pytest.mark.parametrize(
    ("spec", "refusal"),
    [
        ({"joints": ["a"]}, "command.controller names no controller"),
        ({"controller": "c", "joints": []}, "command.joints: expected the controller's joint names"),
        ({"controller": "c", "joints": ["a"], "safe": 2.0, "upper": 1.0}, "within command.lower..upper; not for a"),
        ({"controller": "c", "joints": ["a"], "type": "velocity"}, "command.type is 'velocity'"),
    ],
)
def test_a_bad_command_mapping_is_refused_naming_the_key(spec: dict, refusal: str) -> None:
    with pytest.raises(LayoutError, match=refusal):
        parse_safe(spec, parse_mapping(spec), ())  # the bridge's order: the mapping, then its safe command


PERIOD = 0.05


def test_a_silent_input_is_caught_within_two_control_periods_of_the_message_it_missed() -> None:
    watchdog = InputWatchdog(["joint_states"])
    ticks = [k * PERIOD + 0.01 for k in range(20)]
    last = 0.0
    for t in ticks[:10]:  # a message every control period, then none
        watchdog.seen("joint_states", t - 0.005)
        last = t - 0.005
        assert watchdog.judge(t, 2 * PERIOD) == []
    missed = last + PERIOD
    caught = next(t for t in ticks[10:] if watchdog.judge(t, 2 * PERIOD))
    assert caught - missed <= 2 * PERIOD
    assert watchdog.faults["joint_states"].startswith("silent for")
    watchdog.seen("joint_states", caught + 0.01)
    (back,) = watchdog.judge(caught + PERIOD, 2 * PERIOD)
    assert back.healthy and watchdog.healthy


def test_a_nan_is_caught_at_the_next_tick_and_a_good_message_clears_it() -> None:
    watchdog = InputWatchdog(["odom", "pacman/action"])
    for name in watchdog.inputs:
        watchdog.seen(name, 0.0)
    assert [c.healthy for c in watchdog.judge(0.01, 2 * PERIOD)] == []
    watchdog.seen("odom", 0.02, "odom: twist.twist.linear.x not finite")
    (change,) = watchdog.judge(0.03, 2 * PERIOD)
    assert not change.healthy and "odom: twist.twist.linear.x not finite" in change.message
    watchdog.seen("odom", 0.04)
    watchdog.seen("pacman/action", 0.04)
    assert [c.healthy for c in watchdog.judge(0.05, 2 * PERIOD)] == [True]


def test_a_tick_sends_nothing_while_disabled_or_healthy_else_stops_or_holds() -> None:
    last, safe = np.array([0.3]), np.array([0.0])
    assert tick_command(False, False, last, STOP, safe) is None
    assert tick_command(True, True, last, STOP, safe) is None  # healthy: each action's command went out already
    assert tick_command(True, False, last, STOP, safe) is safe
    assert tick_command(True, False, last, HOLD, safe) is last
    assert tick_command(True, False, None, HOLD, safe) is safe
