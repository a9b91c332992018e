"""pacman-launch follows a committee that grows while it runs: one policy node per member of the manifest as it
is now, not only as it was at start.

The selector's grow manager (nodes/grow_manager.py) adds a member by writing its files and then the manifest
with K+1 members, atomically (committee/growth.py), and undoes one by writing the manifest without it. The
launcher looks at the manifest's file once a second (its size and modification time; the manifest is read only
when they change), starts ``pacman_policy_K`` for a member the manifest gained, brought to active like every
policy node, and stops the node of a member it lost. A manifest that does not load (a hand edit gone wrong) is
named once and left: the running nodes stay as they are. A launcher started on a grown committee plans the grown
members' nodes itself (launch_plan.check_committee), so a restart finds them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

FOLLOW_S = 1.0  # seconds between two looks at the manifest's file


@dataclass
class ManifestFollower:
    """The members the committee's manifest names, as they change."""

    committee: Path
    members: set[int]  # the members whose policy nodes run
    stamp: tuple[int, int] | None = None  # the manifest file's (size, mtime_ns) when last read
    broken: str = field(default="")  # the last load's error, named once

    def changes(self) -> tuple[list[int], list[int], str]:
        """(members gained, members lost, a new load error or "") since the last look."""
        from pacman_ros.committee.directory import MANIFEST_NAME  # keeps pacman-launch --help fast
        from pacman_ros.committee.manifest import ManifestError, load_manifest

        try:
            stat = os.stat(self.committee / MANIFEST_NAME)
        except OSError as err:
            return self._broken(f"{self.committee / MANIFEST_NAME}: {err.strerror}")
        stamp = (stat.st_size, stat.st_mtime_ns)
        if stamp == self.stamp:
            return [], [], ""
        try:
            manifest = load_manifest(self.committee)
        except ManifestError as err:
            return self._broken(str(err))
        self.stamp, self.broken = stamp, ""
        now = {m.index for m in manifest.members}
        gained, lost = sorted(now - self.members), sorted(self.members - now)
        self.members = now
        return gained, lost, ""

    def _broken(self, why: str) -> tuple[list[int], list[int], str]:
        new = why != self.broken
        self.broken = why
        return [], [], why if new else ""
