"""A ROS_DOMAIN_ID of this run's own (a pytest process's, a benchmark's), so two runs on one machine never see
each other.

Ids are claimed with an exclusive lock on a file per id, held for the life of the claiming
process; a crashed run releases its lock with its process. Ids stay within 1..101, the range
whose DDS ports stay below Linux's ephemeral ports.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
from typing import IO

LOCK_DIR = Path("/tmp/pacman-ros-test-domains")
FIRST_ID, LAST_ID = 1, 101


def claim_domain_id() -> tuple[int, IO[str]]:
    """Return a free domain id and the open lock file that holds it (keep it open)."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    span = LAST_ID - FIRST_ID + 1
    start = os.getpid() % span
    for offset in range(span):
        domain = FIRST_ID + (start + offset) % span
        handle = open(LOCK_DIR / f"{domain}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        handle.write(str(os.getpid()))
        handle.flush()
        return domain, handle
    raise RuntimeError(f"all ROS domain ids {FIRST_ID}..{LAST_ID} are held by other test runs")
