"""The process tree below a pid, read from /proc (tests check that nothing a tool started outlives it)."""

from __future__ import annotations

from pathlib import Path


def descendants(root: int) -> set[int]:
    """Every live process below ``root`` (children, their children, ...), not ``root`` itself."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            parent = int(stat.read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(parent, []).append(int(stat.parent.name))
    found: set[int] = set()
    todo = list(children.get(root, []))
    while todo:
        pid = todo.pop()
        found.add(pid)
        todo += children.get(pid, [])
    return found
