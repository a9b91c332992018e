"""The graph's node names and ROS namespaces as pacman-launch and pacman-ctl take them: the one owner of both
(no rclpy: the launcher checks them before any node starts, so a bad name is one clear error instead of five
crashing nodes).

Each node names itself with its constant below; pacman-launch starts member k's policy as ``policy_node(k)``
(``pacman_policy_<k>``), the name the selector, pacman-ctl and pacman-demo address it by."""

from __future__ import annotations

import re

SIM = "pacman_sim"  # the MuJoCo sim (sim_bridge/node.py)
BRIDGE = "pacman_robot_bridge"  # a robot in the sim's place (sim_bridge/robot_bridge.py): a graph has one of the two
SELECTOR = "pacman_selector"
POLICY = "pacman_policy"  # a policy node's own name; the graph's are policy_node(k)
# pacman-launch --composed: the one process serving the members' nodes (a launcher's name, no node has it)
POLICY_HOST = "pacman_policies"
PREFIX = "pacman_"  # every name of the graph's begins with it (a parameter file's other sections are other nodes')
POLICY_NODES = f"{POLICY}_<k>"  # the policies' names, as messages spell them
_POLICY_NODE = re.compile(rf"^{POLICY}_(\d+)$")
_TOKEN = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")  # ROS 2 name tokens: a letter first, then letters, digits, _


def policy_node(member: int) -> str:
    """The name of the node that serves ``member``."""
    return f"{POLICY}_{member}"


def policy_member(name: str) -> int | None:
    """The member a policy node's name says (``pacman_policy_2``: 2); None for any other name."""
    match = _POLICY_NODE.match(name)
    return None if match is None else int(match.group(1))


def checked_namespace(text: str) -> str:
    """``robot1``, ``/robot1`` or ``/fleet/robot1`` as an absolute namespace; "" (or "/") for the root."""
    parts = [p for p in text.strip().strip("/").split("/")] if text.strip().strip("/") else []
    bad = [p for p in parts if not _TOKEN.match(p) or "__" in p]
    if bad:
        raise ValueError(
            f"namespace {text!r}: expected names of letters, digits and single underscores, each starting with a "
            f"letter, separated by '/' (e.g. robot1 or /fleet/robot1); {bad[0]!r} is not one"
        )
    return "/" + "/".join(parts) if parts else ""
