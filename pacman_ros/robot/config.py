"""A robot bridge's whole section at once: the observation, the command, the safe behaviour, the default pose.

``parse_robot`` reads what the params file gives under the bridge's section (``observation``, ``command`` and a
top-level ``default_pose``) and checks the pieces against each other and the committee's sizes: the one
default pose the observation and the command share, the observation's size, the actions' size, a ``task`` slice
only for a family with parameters, the joint readings a safe behaviour needs. One LayoutError naming the key.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pacman_ros.robot.command import MAPPING_KEYS, CommandMapping, parse_mapping
from pacman_ros.robot.layout import LayoutError
from pacman_ros.robot.pose import DEFAULT_POSE
from pacman_ros.robot.safe import SAFE_KEYS, SafeBehaviour, parse_safe
from pacman_ros.robot.terms import ObservationTerms, parse_observation

ROBOT_KEYS = ("observation", "command", DEFAULT_POSE)
"""The bridge section's keys that ``parse_robot`` reads."""
COMMAND_SECTION_KEYS = (*MAPPING_KEYS, *SAFE_KEYS)
"""Every command.<key> (the mapping's and the safe behaviour's)."""


@dataclass(frozen=True)
class RobotConfig:
    """The parsed, cross-checked section."""

    observation: ObservationTerms
    command: CommandMapping
    safe: SafeBehaviour


def parse_robot(
    section: Mapping[str, Any], *, obs_dim: int, action_dim: int, param_dim: int, whose: str = "the committee's"
) -> RobotConfig:
    """The observation, command and safe behaviour of a bridge section, for a committee of ``obs_dim``
    observations, ``action_dim`` actions and ``param_dim`` task parameters (0: none)."""
    observation, command = section.get("observation"), section.get("command")
    if not isinstance(observation, Mapping):
        raise LayoutError(f"observation: expected the layout (slices and their keys); got {observation!r}")
    if not isinstance(command, Mapping):
        raise LayoutError(f"command: expected the command mapping; got {command!r}")
    unknown = [k for k in command if k not in COMMAND_SECTION_KEYS]
    if unknown:
        raise LayoutError(f"command.{unknown[0]}: no such key (expected some of {', '.join(COMMAND_SECTION_KEYS)})")
    mapping = parse_mapping(command, section.get(DEFAULT_POSE))
    mapping.check_size(action_dim, whose)
    terms = parse_observation(observation, action_dim=action_dim, param_dim=param_dim, default_pose=mapping.pose)
    terms.check_size(obs_dim, whose)
    return RobotConfig(terms, mapping, parse_safe(command, mapping, terms.slices))
