"""What a committee's action becomes on the robot: one command per joint of a ros2_control controller.

The action comes in the policy's joint order (``policy_joints``; the controller's when not given) and is put in
the controller's order (``joints``, the order of its ``joints`` parameter, which forward_command_controller
expects in Float64MultiArray.data) by name. Then, joint by joint, per ``mode``:

- ``direct`` (the default): ``command = clip(action * scale + offset, lower, upper)`` (efforts, velocities, or
  whatever the controller takes);
- ``position``: ``target = clip(default_pose + scale * action, lower, upper)``, a position target per joint
  within the joint limits the file gives, moved at most ``max_step`` (rad) from the previous target per tick.
  The gains stay with the controller (a position controller's, or the robot's own PD loop).

Either mode goes out on either controller kind (``type``): Float64MultiArray on ``<controller>/commands``
(forward_command) or a one-point JointTrajectory on ``<controller>/joint_trajectory`` (joint_trajectory,
``trajectory_field: positions`` for position targets). ``check_controller_joints`` refuses a mapping whose
joints are not the controller's declared ``joints``, in set or in order.

``parse_mapping`` reads ``command.<key>`` (``MAPPING_KEYS``) into the mapping; what the robot gets while the
policy does not drive it (``command.safe``) is ``pacman_ros.robot.safe``'s, and ``config.parse_robot`` reads both.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from pacman_ros.robot.layout import LayoutError, names, numbers
from pacman_ros.robot.pose import DEFAULT_POSE, resolve_default_pose

FORWARD_COMMAND, JOINT_TRAJECTORY = "forward_command", "joint_trajectory"
COMMAND_TOPICS = {FORWARD_COMMAND: "commands", JOINT_TRAJECTORY: "joint_trajectory"}
"""The command topic under the controller's name, per controller kind (ros2_control's conventions)."""
TRAJECTORY_FIELDS = ("positions", "velocities", "effort")
DIRECT, POSITION = "direct", "position"
MODES = (DIRECT, POSITION)
MAPPING_KEYS = (
    "type",
    "controller",
    "joints",
    "scale",
    "offset",
    "lower",
    "upper",
    "trajectory_field",
    "mode",
    "policy_joints",
    DEFAULT_POSE,
    "max_step",
)
"""command.<key> that ``parse_mapping`` reads (``safe``, ``damping`` and ``ramp_s`` are the safe module's)."""


def _no_step() -> np.ndarray:
    return np.zeros(0)


@dataclass(frozen=True, kw_only=True)
class CommandMapping:
    """From the committee's action (policy order) to the controller's command (controller order), joint by joint."""

    kind: str  # FORWARD_COMMAND or JOINT_TRAJECTORY
    controller: str
    joints: tuple[str, ...]  # the controller's order
    scale: np.ndarray  # per joint, controller order (as every per-joint list of the file)
    offset: np.ndarray  # direct mode; zeros in position mode (the default pose takes its place)
    lower: np.ndarray
    upper: np.ndarray
    trajectory_field: str  # which JointTrajectoryPoint field carries the command
    mode: str = DIRECT
    policy_joints: tuple[str, ...] = ()  # the policy's order; () means the controller's
    pose: Mapping[str, float] | None = None  # the file's default pose by joint name (shared with the observation)
    max_step: np.ndarray = field(default_factory=_no_step)  # position mode: per joint per tick; empty: no limit

    @property
    def topic(self) -> str:
        """``<controller>/commands`` or ``<controller>/joint_trajectory``."""
        return f"{self.controller}/{COMMAND_TOPICS[self.kind]}"

    @property
    def order(self) -> tuple[str, ...]:
        """The policy's joint order: the order of the action's values."""
        return self.policy_joints or self.joints

    @cached_property
    def permutation(self) -> np.ndarray:
        """Index into the action of each controller joint: ``action[permutation]`` is in the controller's order."""
        order = self.order
        return np.array([order.index(j) for j in self.joints], dtype=np.intp)

    @property
    def default(self) -> np.ndarray:
        """The default pose in the controller's order (zeros when the file gives none)."""
        pose = self.pose or {}
        return np.array([pose.get(j, 0.0) for j in self.joints])

    def check_size(self, action_dim: int, whose: str) -> None:
        if len(self.joints) != action_dim:
            raise LayoutError(
                f"command.joints names {len(self.joints)} joints ({', '.join(self.joints)}), but {whose} actions have "
                f"{action_dim} values"
            )

    def to_controller(self, action: np.ndarray) -> np.ndarray:
        """The action's values in the controller's order (ValueError unless a finite vector of the joints' size)."""
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (len(self.joints),) or not np.isfinite(action).all():
            raise ValueError(f"expected {len(self.joints)} finite action values; got {action.tolist()}")
        return action[self.permutation]

    def target(self, action: np.ndarray) -> np.ndarray:
        """The command for one action, within the limits, before any step limit."""
        values = self.to_controller(action)
        if self.mode == POSITION:
            return np.clip(self.default + self.scale * values, self.lower, self.upper)
        return np.clip(values * self.scale + self.offset, self.lower, self.upper)

    def limit_step(self, target: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
        """``target`` moved at most ``max_step`` per joint from ``previous`` (the last target sent, or the measured
        positions when none was sent); unchanged without a step limit or a previous target."""
        if self.max_step.size == 0 or previous is None:
            return target
        previous = np.asarray(previous, dtype=np.float64)
        limited = np.clip(target, previous - self.max_step, previous + self.max_step)
        return np.clip(limited, self.lower, self.upper)

    def command(self, action: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
        """The joints' command for one action (controller order): the target, step-limited from ``previous``."""
        return self.limit_step(self.target(action), previous)


def check_controller_joints(mapping: CommandMapping, declared: Sequence[str]) -> None:
    """LayoutError quoting both lists unless ``command.joints`` is the controller's ``joints`` parameter, in order
    (a ros2_control controller takes its commands in the order it declares)."""
    declared, named = [str(j) for j in declared], list(mapping.joints)
    if declared == named:
        return
    how = "the same joints in another order" if sorted(declared) == sorted(named) else "other joints"
    raise LayoutError(
        f"command.joints names [{', '.join(named)}], but controller {mapping.controller} declares joints "
        f"[{', '.join(declared)}]: {how}"
    )


def _joint_list(value: Any, key: str) -> tuple[str, ...]:
    return names(
        value, f"command.{key}: expected the controller's joint names in order", f"command.{key} names a joint twice"
    )


def parse_mapping(spec: Mapping[str, Any], default_pose: Any = None) -> CommandMapping:
    """The mapping from its keys (``command.<key>``, MAPPING_KEYS), with the file's top-level ``default_pose``
    (None: none, or the command's own ``command.default_pose``)."""
    kind = spec.get("type", FORWARD_COMMAND)
    if kind not in COMMAND_TOPICS:
        raise LayoutError(f"command.type is {kind!r}: expected one of {', '.join(COMMAND_TOPICS)}")
    mode = spec.get("mode", DIRECT)
    if mode not in MODES:
        raise LayoutError(f"command.mode is {mode!r}: expected one of {', '.join(MODES)}")
    controller = spec.get("controller")
    if not isinstance(controller, str) or not controller.strip("/ "):
        raise LayoutError("command.controller names no controller (expected e.g. effort_controller)")
    joints = _joint_list(spec.get("joints"), "joints")
    policy_joints: tuple[str, ...] = ()
    if spec.get("policy_joints") is not None:
        policy_joints = _joint_list(spec.get("policy_joints"), "policy_joints")
        if set(policy_joints) != set(joints):
            raise LayoutError(
                f"command.policy_joints [{', '.join(policy_joints)}] names other joints than command.joints "
                f"[{', '.join(joints)}]: the action is put in the controller's order by name"
            )
    n = len(joints)
    scale = numbers(spec.get("scale"), n, "command.scale", 1.0, finite=False)
    lower = numbers(spec.get("lower"), n, "command.lower", -np.inf, finite=False)
    upper = numbers(spec.get("upper"), n, "command.upper", np.inf, finite=False)
    if mode == POSITION and spec.get("offset") is not None:
        raise LayoutError("command.offset: a position command's offset is the default pose (default_pose)")
    offset = numbers(spec.get("offset"), n, "command.offset", 0.0, finite=False)
    if not np.all(np.isfinite(scale)) or not np.all(np.isfinite(offset)):
        raise LayoutError("command.scale and command.offset must be finite")
    if np.any(lower > upper):
        bad = [j for j, lo, hi in zip(joints, lower, upper, strict=True) if lo > hi]
        raise LayoutError(f"command.lower is above command.upper for {', '.join(bad)}")
    field_name = spec.get("trajectory_field", "positions")
    if field_name not in TRAJECTORY_FIELDS:
        raise LayoutError(f"command.trajectory_field is {field_name!r}: expected one of {', '.join(TRAJECTORY_FIELDS)}")
    pose = resolve_default_pose(default_pose, spec.get(DEFAULT_POSE), joints)
    max_step = _no_step()
    if mode == POSITION:
        if kind == JOINT_TRAJECTORY and field_name != "positions":
            raise LayoutError(f"command.trajectory_field is {field_name}: position targets go in positions")
        if pose is None:
            raise LayoutError(
                "command.mode is position, but the file gives no default_pose (a top-level default_pose or "
                "command.default_pose): target = default_pose + scale * action"
            )
        if not np.all(np.isfinite(lower)) or not np.all(np.isfinite(upper)):
            unbounded = [j for j, lo, hi in zip(joints, lower, upper, strict=True) if not np.isfinite(lo + hi)]
            raise LayoutError(
                f"command.lower and command.upper: a position command needs finite joint limits; not for "
                f"{', '.join(unbounded)}"
            )
        for j, lo, hi in zip(joints, lower, upper, strict=True):
            if not lo <= pose[j] <= hi:
                raise LayoutError(
                    f"command.lower..upper of joint {j} ({lo:g}..{hi:g}) exclude its default pose {pose[j]:g}"
                )
        if spec.get("max_step") is not None:
            max_step = numbers(spec.get("max_step"), n, "command.max_step", 0.0)
            if np.any(max_step <= 0):
                raise LayoutError(f"command.max_step: expected positive numbers (rad per tick); got {spec['max_step']}")
    elif spec.get("max_step") is not None:
        raise LayoutError("command.max_step: only a position command (command.mode: position) has a step limit")
    return CommandMapping(
        kind=str(kind),
        controller=controller.strip("/ "),
        joints=joints,
        scale=scale,
        offset=offset,
        lower=lower,
        upper=upper,
        trajectory_field=str(field_name),
        mode=str(mode),
        policy_joints=policy_joints,
        pose=pose,
        max_step=max_step,
    )
