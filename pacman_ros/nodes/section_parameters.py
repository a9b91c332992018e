"""A params file's nested keys that a ground parser reads whole: the robot bridge's ``observation``, ``command`` and
``default_pose``, the task stream's ``task_source``.

rclpy flattens a nested mapping of a params file into dotted names (``command.default_pose.FL_hip_joint``) and
takes a value of any type only from a parameter declared with dynamic typing. ``parameter_tree`` declares the keys
a parser knows (so that ``ros2 param describe`` shows them) and every other key the file gives under the prefix
(so that the parser names a misspelt one instead of it being ignored), and gives them back nested as in the file.
"""

from __future__ import annotations

import array
from collections.abc import Iterable
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from pacman_ros.robot.layout import LayoutError


def plain(value: Any) -> Any:
    """A parameter value as the ground's parsers take it (arrays as lists; not set as None)."""
    return list(value) if isinstance(value, (array.array, tuple)) else value


def declare_any(node: Node, name: str, description: str) -> Any:
    """A key declared once (read-only, any type: a number, a string or a list), and its value (None: not set)."""
    if not node.has_parameter(name):
        node.declare_parameter(
            name, None, ParameterDescriptor(description=description, read_only=True, dynamic_typing=True)
        )
    return plain(node.get_parameter(name).value)


def given_under(node: Node, prefix: str) -> list[str]:
    """The names the params file (or ``-p``) sets under ``prefix.``, without the prefix."""
    overrides = getattr(node, "_parameter_overrides", {})  # rclpy keeps a node's overrides unexported
    return [name[len(prefix) + 1 :] for name in overrides if name.startswith(f"{prefix}.")]


def parameter_tree(node: Node, prefix: str, known: Iterable[str], what: str) -> dict[str, Any]:
    """The keys under ``prefix`` that are set, nested as in the file: the ``known`` ones and any other given."""
    out: dict[str, Any] = {}
    for key in dict.fromkeys([*known, *given_under(node, prefix)]):
        value = declare_any(node, f"{prefix}.{key}", f"{what}: its {key} (docs/robot.md).")
        if value is None:
            continue
        *parents, last = key.split(".")
        tree = out
        for part in parents:
            tree = tree.setdefault(part, {})
            if not isinstance(tree, dict):
                raise LayoutError(f"{prefix}.{key}: given both as a value and as a mapping")
        tree[last] = value
    return out
