"""Declaring ROS parameters the same way in every node: a descriptor with a description, always.

``ros2 param describe`` (or ``pacman-ctl``) then tells an operator what each parameter means, which
ones are fixed for the life of the process (read_only) and which ranges are accepted.
"""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node


def declare(
    node: Node,
    name: str,
    default: Any,
    description: str,
    *,
    read_only: bool = False,
    int_range: tuple[int, int] | None = None,
    float_range: tuple[float, float] | None = None,
) -> Any:
    """Declare one parameter with its descriptor and return its value (from a params file or the default)."""
    descriptor = ParameterDescriptor(name=name, description=description, read_only=read_only)
    if int_range is not None:
        descriptor.integer_range = [IntegerRange(from_value=int_range[0], to_value=int_range[1], step=0)]
    if float_range is not None:
        descriptor.floating_point_range = [
            FloatingPointRange(from_value=float_range[0], to_value=float_range[1], step=0.0)
        ]
    return node.declare_parameter(name, default, descriptor).value


def refuse(reason: str) -> SetParametersResult:
    """The answer to a parameter change that is not applied; ``reason`` reaches the caller."""
    return SetParametersResult(successful=False, reason=reason)


def accept() -> SetParametersResult:
    """The answer to a parameter change that is applied."""
    return SetParametersResult(successful=True)
