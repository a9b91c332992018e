"""The full ROS 2 message definition of a type, as rosbag2 stores it in an MCAP schema ("ros2msg").

The .msg file of the type, then every message type it uses (recursively, each once), each after a line of
80 '=' and "MSG: package/Name", read from the share/ folders the message packages were installed into.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 string wstring".split()
)
SEPARATOR = "=" * 80
_BASE_TYPE = re.compile(r"^([A-Za-z0-9_/]+)")


def share_dirs() -> list[Path]:
    """Where installed ROS packages keep their share/ folders: AMENT_PREFIX_PATH, then this Python's prefix."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p] + [sys.prefix]
    return [Path(p) / "share" for p in prefixes]


def msg_text(package: str, name: str) -> str:
    """The text of package/msg/name.msg (FileNotFoundError naming where it was looked for)."""
    for share in share_dirs():
        file = share / package / "msg" / f"{name}.msg"
        if file.is_file():
            return file.read_text()
    raise FileNotFoundError(f"{package}/msg/{name}.msg not found under {', '.join(map(str, share_dirs()))}")


def used_types(text: str, package: str) -> list[tuple[str, str]]:
    """The (package, name) of every message-typed field of a .msg text, in order."""
    found: list[tuple[str, str]] = []
    for line in text.splitlines():
        words = line.split("#", 1)[0].split(None, 1)
        if len(words) < 2 or "=" in words[1]:  # blank, a comment, or a constant (TYPE NAME=value)
            continue
        match = _BASE_TYPE.match(words[0])
        if match is None:
            continue
        base = match.group(1)
        if base in PRIMITIVES:
            continue
        if base == "Header":
            found.append(("std_msgs", "Header"))
        elif "/" in base:
            parts = base.split("/")
            found.append((parts[0], parts[-1]))
        else:
            found.append((package, base))
    return found


def full_definition(type_name: str) -> str:
    """The ros2msg schema of ``type_name`` ("pkg/msg/Name")."""
    package, _, name = type_name.split("/")
    text = msg_text(package, name)
    sections, seen = [text.rstrip("\n")], {(package, name)}
    queue = used_types(text, package)
    while queue:
        dependency = queue.pop(0)
        if dependency in seen:
            continue
        seen.add(dependency)
        body = msg_text(*dependency)
        sections.append(f"{SEPARATOR}\nMSG: {dependency[0]}/{dependency[1]}\n{body.rstrip(chr(10))}")
        queue += used_types(body, dependency[0])
    return "\n".join(sections) + "\n"
