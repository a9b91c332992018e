"""What a committee's action becomes on the robot: one command per joint of a ros2_control controller.

``command = clip(action * scale + offset, lower, upper)``, joint by joint in the controller's order (the
order of its ``joints`` parameter, which forward_command_controller expects in Float64MultiArray.data). The
safe command (sent when the bridge stops, is disabled, or an input goes stale with ``on_stale: stop``)
is given per joint and must lie within the limits.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from pacman_ros.robot.layout import LayoutError, numbers

FORWARD_COMMAND, JOINT_TRAJECTORY = "forward_command", "joint_trajectory"
COMMAND_TOPICS = {FORWARD_COMMAND: "commands", JOINT_TRAJECTORY: "joint_trajectory"}
"""The command topic under the controller's name, per controller kind (ros2_control's conventions)."""
TRAJECTORY_FIELDS = ("positions", "velocities", "effort")
COMMAND_KEYS = ("type", "controller", "joints", "scale", "offset", "lower", "upper", "safe", "trajectory_field")


@dataclass(frozen=True)
class ActionMapping:
    """Per-joint scale, offset and limits from the committee's action to the controller's command."""

    kind: str  # FORWARD_COMMAND or JOINT_TRAJECTORY
    controller: str
    joints: tuple[str, ...]
    scale: np.ndarray
    offset: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    safe: np.ndarray
    trajectory_field: str  # which JointTrajectoryPoint field carries the command

    @property
    def topic(self) -> str:
        """``<controller>/commands`` or ``<controller>/joint_trajectory``."""
        return f"{self.controller}/{COMMAND_TOPICS[self.kind]}"

    def check_size(self, action_dim: int, whose: str) -> None:
        if len(self.joints) != action_dim:
            raise LayoutError(
                f"command.joints names {len(self.joints)} joints ({', '.join(self.joints)}), but {whose} actions have "
                f"{action_dim} values"
            )

    def command(self, action: np.ndarray) -> np.ndarray:
        """The joints' command for one action (ValueError if it is not a finite vector of the joints' size)."""
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (len(self.joints),) or not np.all(np.isfinite(action)):
            raise ValueError(f"expected {len(self.joints)} finite action values; got {action.tolist()}")
        return np.clip(action * self.scale + self.offset, self.lower, self.upper)


def parse_command(spec: Mapping[str, Any]) -> ActionMapping:
    """The mapping from its keys (``command.<key>`` in the params file)."""
    kind = spec.get("type", FORWARD_COMMAND)
    if kind not in COMMAND_TOPICS:
        raise LayoutError(f"command.type is {kind!r}: expected one of {', '.join(COMMAND_TOPICS)}")
    controller = spec.get("controller")
    if not isinstance(controller, str) or not controller.strip("/ "):
        raise LayoutError("command.controller names no controller (expected e.g. effort_controller)")
    joints = spec.get("joints")
    if not isinstance(joints, (list, tuple)) or not joints or not all(isinstance(j, str) and j for j in joints):
        raise LayoutError(f"command.joints: expected the controller's joint names in order; got {joints!r}")
    if len(set(joints)) != len(joints):
        raise LayoutError(f"command.joints names a joint twice: {list(joints)}")
    n = len(joints)
    scale = numbers(spec.get("scale"), n, "command.scale", 1.0, finite=False)
    offset = numbers(spec.get("offset"), n, "command.offset", 0.0, finite=False)
    lower = numbers(spec.get("lower"), n, "command.lower", -np.inf, finite=False)
    upper = numbers(spec.get("upper"), n, "command.upper", np.inf, finite=False)
    if not np.all(np.isfinite(scale)) or not np.all(np.isfinite(offset)):
        raise LayoutError("command.scale and command.offset must be finite")
    if np.any(lower > upper):
        bad = [j for j, lo, hi in zip(joints, lower, upper, strict=True) if lo > hi]
        raise LayoutError(f"command.lower is above command.upper for {', '.join(bad)}")
    safe = numbers(spec.get("safe"), n, "command.safe", 0.0, finite=False)
    outside = [j for j, s, lo, hi in zip(joints, safe, lower, upper, strict=True) if not lo <= s <= hi]
    if outside or not np.all(np.isfinite(safe)):
        raise LayoutError(f"command.safe must be finite and within command.lower..upper; not for {', '.join(outside)}")
    field = spec.get("trajectory_field", "positions")
    if field not in TRAJECTORY_FIELDS:
        raise LayoutError(f"command.trajectory_field is {field!r}: expected one of {', '.join(TRAJECTORY_FIELDS)}")
    return ActionMapping(str(kind), controller.strip("/ "), tuple(joints), scale, offset, lower, upper, safe, field)
