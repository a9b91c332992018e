"""Which install extra each offline command needs, checked before the command imports it.

The base install is what a robot runs (pyproject.toml); the training, simulator, experiment and Meta-World
commands need an extra. Importing one of them where its extra is missing prints one line naming the extra
to install and exits 2, instead of an ImportError from deep inside torch or MuJoCo. The extras' contents
are read from the installed package's own metadata, so pyproject.toml stays their one list.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.metadata
import re
import sys
from collections.abc import Sequence
from types import ModuleType

DISTRIBUTION = "pacman-ros"
# module -> (the console command, the extra it needs)
COMMANDS = {
    "pacman_ros.tools.train": ("pacman-train", "train"),
    "pacman_ros.tools.evaluate": ("pacman-eval", "train"),
    "pacman_ros.tools.cluster": ("pacman-cluster", "train"),
    "pacman_ros.tools.demo": ("pacman-demo", "train"),
    "pacman_ros.tools.grow_worker": ("pacman_ros.tools.grow_worker", "train"),  # spawned by the grow node
    "pacman_ros.tools.experiment": ("pacman-experiment", "experiments"),
    "pacman_ros.tools.cover_draws": ("pacman-cover-draws", "experiments"),
    "pacman_ros.tools.sim": ("pacman-sim", "sim"),
    "pacman_ros.tools.export": ("pacman-export", "sim"),
    "pacman_ros.tools.import_members": ("pacman-import", "sim"),
}
EXIT_MISSING_EXTRA = 2
_REQUIREMENT = re.compile(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(?:\[([^\]]*)\])?")
_EXTRA_MARKER = re.compile(r"""extra\s*==\s*["']([^"']+)["']""")


def missing(extra: str) -> list[str] | None:
    """The distributions of ``extra`` (and the extras it names) that are not installed; None when the package's
    metadata cannot be read (run from a source tree), where nothing can be said."""
    try:
        requires = importlib.metadata.requires(DISTRIBUTION) or []
    except importlib.metadata.PackageNotFoundError:
        return None
    wanted, seen, absent = [extra], set(), []
    while wanted:
        current = wanted.pop()
        seen.add(current)
        for line in requires:
            requirement, _, marker = line.partition(";")
            if not ((m := _EXTRA_MARKER.search(marker)) and m.group(1) == current):
                continue
            parsed = _REQUIREMENT.match(requirement)
            if parsed is None:
                continue
            name, extras = parsed.group(1), parsed.group(2)
            if name.lower().replace("_", "-") == DISTRIBUTION:
                wanted += [e.strip() for e in (extras or "").split(",") if e.strip() and e.strip() not in seen]
                continue
            try:
                importlib.metadata.distribution(name)
            except importlib.metadata.PackageNotFoundError:
                absent.append(name)
    return absent


def require(command: str, extra: str) -> None:
    """Exit 2 with one line naming the extra when ``command`` cannot run on this install."""
    absent = missing(extra)
    if absent:
        print(
            f"{command}: needs the '{extra}' extra (missing {', '.join(absent)}): pip install 'pacman-ros[{extra}]'",
            file=sys.stderr,
        )
        raise SystemExit(EXIT_MISSING_EXTRA)


class _ExtraCheck(importlib.abc.MetaPathFinder):
    """Checks a command's extra the moment its module is imported, then lets the normal finders load it."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname in COMMANDS:
            require(*COMMANDS[fullname])
        return None


def install() -> None:
    """Put the check in front of the import system once (pacman_ros/tools/__init__.py calls this)."""
    if not any(isinstance(f, _ExtraCheck) for f in sys.meta_path):
        sys.meta_path.insert(0, _ExtraCheck())
