"""The robot's default pose: one per params file, shared by the observation and the command.

A position policy's action is an offset from a default pose (``target = default_pose + scale * action``), and
its observation holds the joint positions relative to the same pose (``offset: default_pose``). The pose is
given once: a top-level ``default_pose`` beside ``observation`` and ``command``, or ``command.default_pose``
(never both). Either form names every joint of ``command.joints``:

- a mapping joint -> position (``{fl_hip: 0.1, fl_thigh: 0.8, ...}``), in any order;
- a list of positions in the order of ``command.joints`` (the controller's order).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from pacman_ros.robot.layout import LayoutError

DEFAULT_POSE = "default_pose"


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and bool(np.isfinite(value))


def parse_default_pose(value: Any, joints: Sequence[str], where: str = DEFAULT_POSE) -> dict[str, float]:
    """The pose by joint name, for exactly ``joints`` (the controller's, in its order for the list form)."""
    if isinstance(value, Mapping):
        names = [str(k) for k in value]
        unknown = [n for n in names if n not in joints]
        if unknown:
            raise LayoutError(
                f"{where} names joints the command does not have: {', '.join(unknown)} (command.joints: "
                f"{', '.join(joints)})"
            )
        missing = [j for j in joints if j not in value]
        if missing:
            raise LayoutError(f"{where} lacks joints {', '.join(missing)} (it must name every joint of command.joints)")
        bad = [str(k) for k, v in value.items() if not _number(v)]
        if bad:
            raise LayoutError(f"{where}: the positions of {', '.join(bad)} are not finite numbers")
        return {j: float(value[j]) for j in joints}
    if isinstance(value, (list, tuple)):
        if len(value) != len(joints):
            raise LayoutError(
                f"{where} has {len(value)} values for the {len(joints)} joints of command.joints ({', '.join(joints)})"
            )
        if not all(_number(v) for v in value):
            raise LayoutError(f"{where}: expected finite numbers; got {list(value)}")
        return {j: float(v) for j, v in zip(joints, value, strict=True)}
    raise LayoutError(
        f"{where}: expected a mapping joint -> position, or a list in command.joints' order; got {value!r}"
    )


def resolve_default_pose(top_level: Any, in_command: Any, joints: Sequence[str]) -> dict[str, float] | None:
    """The one default pose of a params file (a top-level ``default_pose`` or ``command.default_pose``), or None."""
    if top_level is not None and in_command is not None:
        raise LayoutError(
            "default_pose is given twice (default_pose and command.default_pose): one pose is shared by the "
            "observation and the command"
        )
    if top_level is not None:
        return parse_default_pose(top_level, joints, DEFAULT_POSE)
    if in_command is not None:
        return parse_default_pose(in_command, joints, f"command.{DEFAULT_POSE}")
    return None
