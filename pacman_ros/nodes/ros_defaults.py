"""Network defaults applied by every node and tool before rclpy starts.

DDS discovery multicasts on the machine's network interfaces by default. pacman-ros keeps
discovery on loopback unless the user has chosen otherwise, so a fresh install never sends
traffic to another address. Set ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET (and ROS_DOMAIN_ID) for a
real multi-machine deployment.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping

DISCOVERY_RANGE_VAR = "ROS_AUTOMATIC_DISCOVERY_RANGE"
DEFAULT_DISCOVERY_RANGE = "LOCALHOST"


def apply_ros_defaults(environ: MutableMapping[str, str] = os.environ) -> None:
    """Keep DDS discovery on loopback unless the user set a range; call before rclpy.init."""
    if not environ.get(DISCOVERY_RANGE_VAR):
        environ[DISCOVERY_RANGE_VAR] = DEFAULT_DISCOVERY_RANGE
