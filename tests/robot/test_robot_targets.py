"""Position targets, joint maps and safe behaviours without ROS: the policy's order put in the controller's by
name, targets around the default pose within the joint limits and a step limit, the controller's declared
joints checked, hold_position, damping and the ramp on enable; every bad mapping refused in one line."""

from __future__ import annotations

import math
from types import SimpleNamespace as NS

import numpy as np
import pytest

from pacman_ros.robot.command import POSITION, check_controller_joints, parse_mapping
from pacman_ros.robot.config import parse_robot
from pacman_ros.robot.layout import LayoutError, MissingValueError
from pacman_ros.robot.safe import CONSTANT, DAMPING, HOLD_POSITION, Ramp, parse_safe, ramp
from pacman_ros.robot.terms import parse_observation

CONTROLLER = ["fl_hip", "fl_knee", "fr_hip", "fr_knee"]  # the robot's order: leg by leg
POLICY = ["fl_hip", "fr_hip", "fl_knee", "fr_knee"]  # the policy's: all hips, then all knees
POSE = {"fl_hip": 0.1, "fl_knee": -0.8, "fr_hip": -0.1, "fr_knee": -0.8}
LIMITS = {"lower": [-0.5, -2.0, -0.5, -2.0], "upper": [0.5, 0.0, 0.5, 0.0]}


def position(**keys: object) -> dict:
    return {"type": "forward_command", "controller": "position_controller", "mode": "position",
            "joints": CONTROLLER, "policy_joints": POLICY, "scale": 0.25, **LIMITS, **keys}  # fmt: skip


def test_a_position_target_is_the_default_pose_plus_the_scaled_action_in_the_controllers_order() -> None:
    mapping = parse_mapping(position(), default_pose=POSE)
    assert mapping.mode == POSITION and mapping.topic == "position_controller/commands"
    np.testing.assert_array_equal(mapping.permutation, [0, 2, 1, 3])
    action = np.array([0.4, -0.4, 0.8, -0.8])  # policy order: fl_hip, fr_hip, fl_knee, fr_knee, each its own
    expected = [0.1 + 0.1, -0.8 + 0.2, -0.1 - 0.1, -0.8 - 0.2]  # controller order: fl_hip, fl_knee, fr_hip, fr_knee
    np.testing.assert_allclose(mapping.command(action), expected, atol=1e-15)
    np.testing.assert_allclose(mapping.command(np.array([4.0, -4.0, 8.0, -8.0])), [0.5, 0.0, -0.5, -2.0])  # limits
    np.testing.assert_allclose(mapping.command(np.zeros(4)), [0.1, -0.8, -0.1, -0.8])  # zero action: the pose
    with pytest.raises(ValueError, match="expected 4 finite action values"):
        mapping.command(np.array([0.0, math.nan, 0.0, 0.0]))
    trajectory = parse_mapping(position(type="joint_trajectory", controller="jtc"), default_pose=POSE)
    assert trajectory.topic == "jtc/joint_trajectory" and trajectory.trajectory_field == "positions"


def test_max_step_limits_each_joints_move_per_tick() -> None:
    mapping = parse_mapping(position(max_step=[0.05, 0.1, 0.05, 0.1]), default_pose=POSE)
    measured = np.array([0.1, -0.8, -0.1, -0.8])
    far = np.array([2.0, -2.0, 4.0, -4.0])  # policy order; hips to +-0.5, knees to 0 and -1.8: far from the pose
    assert np.allclose(mapping.command(far), [0.5, 0.0, -0.5, -1.8])  # no previous target: no step limit
    previous, targets = measured, []
    for _ in range(12):
        target = mapping.command(far, previous)
        assert np.all(np.abs(target - previous) <= mapping.max_step + 1e-15)
        previous = target
        targets.append(target)
    np.testing.assert_allclose(targets[0], [0.15, -0.7, -0.15, -0.9])
    np.testing.assert_allclose(targets[-1], [0.5, 0.0, -0.5, -1.8])  # reached, then held


def test_a_direct_command_is_put_in_the_controllers_order_too() -> None:
    spec = {"controller": "effort_controller", "joints": CONTROLLER, "policy_joints": POLICY,
            "scale": [1.0, 2.0, 3.0, 4.0], "offset": 0.5}  # fmt: skip
    mapping = parse_mapping(spec)
    np.testing.assert_allclose(mapping.command(np.array([1.0, 2.0, 3.0, 4.0])), [1.5, 6.5, 6.5, 16.5])
    assert parse_safe(spec, mapping, ()).constant.tolist() == [0.0] * 4  # no command.safe: zeros


def test_the_controllers_declared_joints_are_checked_in_set_and_order() -> None:
    mapping = parse_mapping(position(), default_pose=POSE)
    check_controller_joints(mapping, CONTROLLER)
    with pytest.raises(LayoutError) as caught:
        check_controller_joints(mapping, ["fl_knee", "fl_hip", "fr_hip", "fr_knee"])
    assert str(caught.value) == (
        "command.joints names [fl_hip, fl_knee, fr_hip, fr_knee], but controller position_controller declares joints "
        "[fl_knee, fl_hip, fr_hip, fr_knee]: the same joints in another order"
    )
    with pytest.raises(LayoutError, match=r"declares joints \[fl_hip, fl_knee, fr_hip\]: other joints"):
        check_controller_joints(mapping, ["fl_hip", "fl_knee", "fr_hip"])


BAD_MAPPINGS = {
    "limits-exclude-the-pose": (
        position(lower=[-0.5, -2.0, 0.0, -2.0]), POSE,
        r"command.lower..upper of joint fr_hip \(0..0.5\) exclude its default pose -0.1",
    ),
    "pose-wrong-length": (position(), [0.1, -0.8, -0.1], r"default_pose has 3 values for the 4 joints of command"),
    "pose-unknown-joint": (
        position(), {**POSE, "rl_hip": 0.0}, r"default_pose names joints the command does not have: rl_hip"
    ),
    "pose-lacks-a-joint": (position(), {"fl_hip": 0.1}, r"default_pose lacks joints fl_knee, fr_hip, fr_knee"),
    "pose-twice": (position(default_pose=[0.0] * 4), POSE, r"default_pose is given twice"),
    "no-pose": (position(), None, r"command.mode is position, but the file gives no default_pose"),
    "unbounded": (position(upper=[0.5, math.inf, 0.5, 0.0]), POSE, r"needs finite joint limits; not for fl_knee"),
    "offset": (position(offset=0.1), POSE, r"command.offset: a position command's offset is the default pose"),
    "max-step-direct": (
        {"controller": "c", "joints": ["a"], "max_step": 0.1}, None, r"command.max_step: only a position command"
    ),
    "max-step-zero": (position(max_step=0.0), POSE, r"command.max_step: expected positive numbers"),
    "trajectory-velocities": (
        position(type="joint_trajectory", trajectory_field="velocities"), POSE, r"position targets go in positions"
    ),
    "policy-joints-differ": (
        position(policy_joints=["fl_hip", "fr_hip", "fl_knee", "rr_knee"]), POSE,
        r"command.policy_joints \[fl_hip, fr_hip, fl_knee, rr_knee\] names other joints than command.joints "
        r"\[fl_hip, fl_knee, fr_hip, fr_knee\]",
    ),
    "mode": ({"controller": "c", "joints": ["a"], "mode": "velocity"}, None, r"command.mode is 'velocity'"),
}  # fmt: skip


@pytest.mark.parametrize(("spec", "pose", "refusal"), list(BAD_MAPPINGS.values()), ids=list(BAD_MAPPINGS))
def test_a_bad_mapping_is_refused_in_one_line_naming_the_key(spec: dict, pose: object, refusal: str) -> None:
    with pytest.raises(LayoutError, match=refusal) as caught:
        parse_mapping(spec, default_pose=pose)
    assert "\n" not in str(caught.value)


def state_slices(*fields: str) -> tuple:
    specs = {f: {"type": "joint_state", "topic": "joint_states", "field": f, "joints": POLICY} for f in fields}
    return parse_observation({"slices": list(specs), **specs}, action_dim=4, param_dim=0).slices


def js(position: list[float], velocity: list[float]) -> NS:
    names = ["fr_knee", "fl_hip", "fr_hip", "fl_knee"]  # the broadcaster's order; read by name
    by_name = dict(zip(CONTROLLER, zip(position, velocity)))
    return NS(name=names, position=[by_name[n][0] for n in names], velocity=[by_name[n][1] for n in names], effort=[])


def test_hold_position_holds_the_positions_measured_at_take_over() -> None:
    mapping = parse_mapping(position(), default_pose=POSE)
    safe = parse_safe({"safe": "hold_position"}, mapping, state_slices("position", "velocity"))
    assert safe.kind == HOLD_POSITION and safe.joint_topic == "joint_states" and safe.needs_positions
    measured = safe.positions(js([0.2, -1.0, -0.2, -2.5], [0.0] * 4))
    np.testing.assert_array_equal(measured, [0.2, -1.0, -0.2, -2.5])
    held = safe.take_over(measured)
    np.testing.assert_array_equal(held.command(), [0.2, -1.0, -0.2, -2.0])  # within the limits
    np.testing.assert_array_equal(held.command(np.ones(4)), [0.2, -1.0, -0.2, -2.0])  # held, whatever comes
    with pytest.raises(ValueError, match="hold_position takes over from measured joint positions"):
        safe.take_over(None)
    with pytest.raises(MissingValueError, match="no joint fl_knee"):
        safe.positions(NS(name=["fl_hip", "fr_hip", "fr_knee"], position=[0.0] * 3, velocity=[], effort=[]))


def test_damping_opposes_the_measured_velocities() -> None:
    mapping = parse_mapping({"controller": "effort_controller", "joints": CONTROLLER, "policy_joints": POLICY,
                             "lower": -10.0, "upper": 10.0})  # fmt: skip
    safe = parse_safe({"safe": "damping", "damping": [1.0, 2.0, 3.0, 50.0]}, mapping, state_slices("velocity"))
    assert safe.kind == DAMPING and safe.needs_velocities and not safe.needs_positions
    command = safe.take_over()
    velocities = safe.velocities(js([0.0] * 4, [1.0, -0.5, 0.25, 1.0]))
    np.testing.assert_allclose(command.command(velocities), [-1.0, 1.0, -0.75, -10.0])  # the last within limits
    np.testing.assert_array_equal(command.command(np.array([math.nan, 1.0, 0.0, 0.0])), [0.0, -2.0, 0.0, 0.0])
    np.testing.assert_array_equal(command.command(None), [0.0] * 4)  # no velocities: zero effort


def test_a_constant_safe_command_is_todays() -> None:
    mapping = parse_mapping({"controller": "c", "joints": ["a", "b"], "lower": -1.0, "upper": 1.0})
    safe = parse_safe({"safe": [0.5, -0.5]}, mapping, ())
    assert safe.kind == CONSTANT and not safe.needs_positions and not safe.needs_velocities
    np.testing.assert_array_equal(safe.take_over().command(), [0.5, -0.5])


def test_the_ramp_blends_from_the_measured_pose_to_the_policys_targets() -> None:
    mapping = parse_mapping(position(), default_pose=POSE)
    safe = parse_safe({"safe": "hold_position", "ramp_s": 2.0}, mapping, state_slices("position"))
    start, target = np.array([0.0, -2.0, 0.0, -2.0]), np.array([0.1, -0.8, -0.1, -0.8])
    blend = safe.start_ramp(start, now=10.0)
    assert isinstance(blend, Ramp)
    np.testing.assert_allclose(blend.blend(target, 10.0), start)
    np.testing.assert_allclose(blend.blend(target, 10.5), start + 0.25 * (target - start))
    np.testing.assert_allclose(blend.blend(target, 11.0), (start + target) / 2)
    np.testing.assert_allclose(blend.blend(target, 12.0), target)
    np.testing.assert_allclose(blend.blend(target, 30.0), target)
    assert not blend.done(11.9) and blend.done(12.0)
    np.testing.assert_allclose(ramp(start, target, -1.0, 2.0), start)  # before the start: still the start
    assert parse_safe({"safe": "hold_position"}, mapping, state_slices("position")).start_ramp(start, 0.0) is None


EFFORT = {"controller": "effort_controller", "joints": CONTROLLER, "lower": -5.0, "upper": 5.0}
BAD_SAFE = {
    "damping-without-velocities": (
        {**EFFORT, "safe": "damping", "damping": 1.0}, ("position",),
        r"command.safe: damping needs the joint velocities of fl_hip, fl_knee, fr_hip, fr_knee, and no joint_state "
        r"slice of the observation reads them",
    ),
    "damping-on-a-position-command": (
        {**position(), "safe": "damping", "damping": 1.0}, ("velocity",),
        r"command.safe: damping sends efforts, but command.mode is position",
    ),
    "damping-on-trajectory-positions": (
        {**EFFORT, "type": "joint_trajectory", "safe": "damping", "damping": 1.0}, ("velocity",),
        r"damping sends efforts, but command.trajectory_field is positions",
    ),
    "damping-without-gains": ({**EFFORT, "safe": "damping"}, ("velocity",), r"command.damping: safe: damping needs"),
    "damping-negative": ({**EFFORT, "safe": "damping", "damping": -1.0}, ("velocity",), r"expected gains >= 0"),
    "gains-without-damping": ({**EFFORT, "damping": 1.0}, ("velocity",), r"command.damping: only safe: damping"),
    "hold-without-positions": (
        {**position(), "safe": "hold_position"}, ("velocity",), r"command.safe: hold_position needs the joint positions"
    ),
    "hold-on-trajectory-effort": (
        {**EFFORT, "type": "joint_trajectory", "trajectory_field": "effort", "safe": "hold_position"}, ("position",),
        r"hold_position sends positions, but command.trajectory_field is effort",
    ),
    "ramp-on-direct": ({**EFFORT, "ramp_s": 1.0}, ("position",), r"command.ramp_s: a ramp blends position targets"),
    "ramp-without-positions": ({**position(), "safe": [0.0, -0.5, 0.0, -0.5], "ramp_s": 1.0}, ("velocity",),
                               r"command.ramp_s: the ramp needs the joint positions"),
    "ramp-negative": ({**position(), "ramp_s": -1.0}, ("position",), r"command.ramp_s is -1.0"),
    "unknown": ({**EFFORT, "safe": "limp"}, ("position",), r"command.safe is 'limp'"),
    "constant-outside": ({**EFFORT, "safe": 6.0}, ("position",), r"within command.lower..upper; not for fl_hip"),
}  # fmt: skip


@pytest.mark.parametrize(("spec", "fields", "refusal"), list(BAD_SAFE.values()), ids=list(BAD_SAFE))
def test_a_bad_safe_behaviour_is_refused_in_one_line_naming_the_key(spec: dict, fields: tuple, refusal: str) -> None:
    mapping = parse_mapping(spec, default_pose=POSE if spec.get("mode") == POSITION else None)
    with pytest.raises(LayoutError, match=refusal) as caught:
        parse_safe(spec, mapping, state_slices(*fields))
    assert "\n" not in str(caught.value)


def test_a_whole_section_is_checked_at_once() -> None:
    section = {
        "default_pose": POSE,
        "observation": {"slices": ["q", "v", "a"],
                        "q": {"type": "joint_state", "topic": "joint_states", "field": "position", "joints": POLICY,
                              "offset": "default_pose"},
                        "v": {"type": "joint_state", "topic": "joint_states", "field": "velocity", "joints": POLICY},
                        "a": {"type": "last_action"}},
        "command": {**position(), "safe": "hold_position", "ramp_s": 1.5, "max_step": 0.1},
    }  # fmt: skip
    robot = parse_robot(section, obs_dim=12, action_dim=4, param_dim=0)
    assert robot.command.pose == POSE and robot.safe.kind == HOLD_POSITION and robot.safe.ramp_s == 1.5
    np.testing.assert_array_equal(robot.observation.slices[0].reference, [0.1, -0.1, -0.8, -0.8])  # policy order
    with pytest.raises(LayoutError, match=r"gives 12 values \(q 4, v 4, a 4\), but the committee's observation has 13"):
        parse_robot(section, obs_dim=13, action_dim=4, param_dim=0)
    with pytest.raises(LayoutError, match=r"command.joints names 4 joints .* but the committee's actions have 3"):
        parse_robot(section, obs_dim=12, action_dim=3, param_dim=0)
    with pytest.raises(LayoutError, match=r"command.kp: no such key"):
        parse_robot({**section, "command": {**section["command"], "kp": 20.0}}, obs_dim=12, action_dim=4, param_dim=0)


def test_a_one_slice_observation_gives_the_safe_module_its_joint_readings_too() -> None:
    spec = {"slices": ["v"], "v": {"type": "joint_state", "topic": "js", "field": "velocity", "joints": ["a"]}}
    terms = parse_observation(spec, action_dim=1, param_dim=0)
    mapping = parse_mapping({"controller": "c", "joints": ["a"]})
    assert parse_safe({"safe": "damping", "damping": 2.0}, mapping, terms.slices).joint_topic == "js"
