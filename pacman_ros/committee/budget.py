"""Memory and time budgets for committee construction: how big a chunk may be, when to stop.

Covers of 100,000+ tasks cannot hold anything n x n. Every large array in the committee package
is sized from one ``Budget``, and anything that cannot fit it, or runs past its time limit, is
refused with a ``BudgetError`` that names the budget and what to change, never a numpy traceback
or an OOM kill.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

GIB = 1 << 30
DEFAULT_MAX_MEMORY = 2 * GIB  # bytes for the arrays a cover allocates (the process itself comes on top)
CHUNK_CAP = 32 << 20  # bytes per streamed chunk: larger chunks fall out of cache and only cost memory
_UNITS = {
    "": 1,
    "b": 1,
    "k": 1 << 10,
    "kib": 1 << 10,
    "m": 1 << 20,
    "mib": 1 << 20,
    "g": GIB,
    "gib": GIB,
    "kb": 10**3,
    "mb": 10**6,
    "gb": 10**9,
}


class BudgetError(ValueError):
    """An instance over the memory or time budget; the message says which budget and what to change."""


def parse_size(text: str) -> int:
    """Bytes from '2GiB', '512MiB', '1.5G' or a plain number of bytes; ValueError on anything else."""
    match = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([a-zA-Z]*)\s*", str(text))
    unit = match.group(2).lower() if match else ""
    if match is None or unit not in _UNITS:
        raise ValueError(f"expected a size such as 2GiB, 512MiB or a number of bytes; got {text!r}")
    return int(float(match.group(1)) * _UNITS[unit])


def format_size(nbytes: float) -> str:
    """A byte count the way a user would type it back into --max-memory."""
    for unit, size in (("GiB", GIB), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if nbytes >= size:
            return f"{nbytes / size:.1f} {unit}"
    return f"{int(nbytes)} B"


@dataclass
class Budget:
    """Limits for one cover: ``max_memory`` bytes for its arrays, ``max_seconds`` of wall time (None: no limit)."""

    max_memory: int = DEFAULT_MAX_MEMORY
    max_seconds: float | None = None
    started: float = field(default_factory=time.perf_counter)

    def __post_init__(self) -> None:
        if isinstance(self.max_memory, bool) or not isinstance(self.max_memory, int) or self.max_memory < 1 << 20:
            raise ValueError(f"max_memory must be an integer number of bytes >= 1 MiB; got {self.max_memory!r}")
        if self.max_seconds is not None and not self.max_seconds > 0:
            raise ValueError(f"max_seconds must be > 0 or None; got {self.max_seconds!r}")

    @property
    def chunk_bytes(self) -> int:
        """Bytes one streamed temporary may take: a quarter of the budget, at most ``CHUNK_CAP``."""
        return min(CHUNK_CAP, self.max_memory // 4)

    def require(self, nbytes: float, what: str, change: str) -> None:
        """BudgetError unless an allocation of ``nbytes`` for ``what`` fits; ``change`` says what to do instead."""
        if nbytes > self.max_memory:
            raise BudgetError(
                f"{what} needs {format_size(nbytes)}, over the memory budget of "
                f"{format_size(self.max_memory)} (--max-memory); {change}"
            )

    def check_time(self, what: str) -> None:
        """BudgetError once the time budget is spent, so a long cover stops with a reason instead of running on."""
        if self.max_seconds is not None and time.perf_counter() - self.started > self.max_seconds:
            raise BudgetError(
                f"{what} ran past the time budget of {self.max_seconds:g} s (--max-seconds); "
                "raise --max-seconds or make the instance smaller (fewer --candidates, "
                "a larger --epsilon, another --method)"
            )

    def rows(self, n: int, row_bytes: float) -> Iterator[slice]:
        """Consecutive row slices of ``range(n)`` whose temporaries (``row_bytes`` each) fit one chunk."""
        step = max(1, int(self.chunk_bytes // max(1.0, row_bytes)))
        for start in range(0, n, step):
            yield slice(start, min(n, start + step))
