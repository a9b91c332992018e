"""ROS namespaces as pacman-launch and pacman-ctl take them (no rclpy: the launcher checks them before
any node starts, so a bad name is one clear error instead of five crashing nodes)."""

from __future__ import annotations

import re

_TOKEN = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")  # ROS 2 name tokens: a letter first, then letters, digits, _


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
