"""When a deployed committee asks to grow, and where each request stands: the selector's book of grow requests.

A task outside every epsilon-ball is served by the nearest member; PACMAN's few-shot guarantee says a copy of that
member fine-tuned on the task serves it better. With ``grow: ask`` or ``auto`` the selector opens a request for
such a task (``ask`` waits for ``pacman-ctl grow --accept ID``; ``auto`` is accepted at once), under four bounds:
the committee stays at most ``max_members``; one request is open at a time (training costs a core); a new one waits
``interval_s`` after the last; and a task that was asked for before, or that a member was grown for, is not asked
again (a refused gate would refuse again). The book is pure bookkeeping (no ROS, no clock of its own: the caller
passes the time); the selector's grow manager (nodes/grow_manager.py) publishes it and runs the worker.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

OFF, ASK, AUTO = "off", "ask", "auto"
GROW_MODES = (OFF, ASK, AUTO)
ASKED, ACCEPTED, TRAINING, ADDED, REFUSED, FAILED, UNDONE = (
    "asked",
    "accepted",
    "training",
    "added",
    "refused",
    "failed",
    "undone",
)
OPEN_STATES = (ASKED, ACCEPTED, TRAINING)
"""States of a request still under way: while one is, no other is opened."""
SAME_TASK_ATOL = 1e-9  # parameters this close are one task (the selector's parameters come from one resolve)


class GrowRequestError(ValueError):
    """A command the book refuses (an unknown id, a request in the wrong state): the message says why."""


@dataclass
class GrowRequest:
    """One request: the task, the member that serves it meanwhile, and how far its growth has come."""

    id: str
    task_id: str
    params: np.ndarray
    nearest: int
    distance: float
    state: str
    steps_total: int
    steps_done: int = 0
    member: int = -1  # the new member's index once added
    candidate_return: float = math.nan
    incumbent_return: float = math.nan
    message: str = ""


@dataclass
class GrowBook:
    """The requests one selector opened, in order, and the bounds it opens them under."""

    mode: str
    max_members: int
    interval_s: float
    steps: int
    taken: frozenset[str] = frozenset()  # ids used before this book (an earlier selector's: staging, manifest)
    requests: list[GrowRequest] = field(default_factory=list)
    last_opened_at: float | None = None

    def __post_init__(self) -> None:
        if self.mode not in GROW_MODES:
            raise ValueError(f"grow is {self.mode!r}: expected one of {', '.join(GROW_MODES)}")
        if self.steps < 1:
            raise ValueError(f"grow_steps is {self.steps}: expected env steps >= 1")
        if not math.isfinite(self.interval_s) or self.interval_s < 0:
            raise ValueError(f"grow_interval_s is {self.interval_s}: expected seconds >= 0")

    def check_bound(self, k: int) -> None:
        """ValueError when ``max_members`` is below the committee's K (with growth on: it could never hold)."""
        if self.mode != OFF and self.max_members < k:
            raise ValueError(f"max_members is {self.max_members}, below the committee's K={k}")

    def open_request(self) -> GrowRequest | None:
        return next((r for r in self.requests if r.state in OPEN_STATES), None)

    def consider(
        self,
        task_id: str,
        params: np.ndarray,
        nearest: int,
        distance: float,
        k: int,
        grown_for: Sequence[np.ndarray],
        now: float,
    ) -> GrowRequest | None:
        """A new request for an uncovered task, if the mode and every bound allow one (else None)."""
        if self.mode == OFF or k >= self.max_members or self.open_request() is not None:
            return None
        if self.last_opened_at is not None and now - self.last_opened_at < self.interval_s:
            return None
        params = np.asarray(params, dtype=np.float64)
        seen = [r.params for r in self.requests if r.state != UNDONE] + list(grown_for)
        if any(p.shape == params.shape and np.allclose(p, params, rtol=0, atol=SAME_TASK_ATOL) for p in seen):
            return None
        request_id = self.next_id()
        request = GrowRequest(
            id=request_id,
            task_id=task_id,
            params=params.copy(),
            nearest=nearest,
            distance=float(distance),
            state=ACCEPTED if self.mode == AUTO else ASKED,
            steps_total=self.steps,
            message="training starts" if self.mode == AUTO else f"waiting for pacman-ctl grow --accept {request_id}",
        )
        self.requests.append(request)
        self.last_opened_at = now
        return request

    def next_id(self) -> str:
        """grow_1, grow_2, ...: the first id neither this book nor an earlier one used (a request's id names its
        staging folder, which a selector started again must not take for another task's)."""
        used = self.taken | {r.id for r in self.requests}
        n = len(self.requests) + 1
        while f"grow_{n}" in used:
            n += 1
        return f"grow_{n}"

    def get(self, request_id: str) -> GrowRequest:
        for request in self.requests:
            if request.id == request_id:
                return request
        known = ", ".join(r.id for r in self.requests) or "none yet"
        raise GrowRequestError(f"no grow request {request_id!r} (requests: {known})")

    def accept(self, request_id: str) -> GrowRequest:
        """An asked request, accepted: its training may start."""
        request = self.get(request_id)
        if request.state != ASKED:
            raise GrowRequestError(f"{request_id} is {request.state}, not asked: only an asked request is accepted")
        request.state, request.message = ACCEPTED, "training starts"
        return request

    def retry(self, request_id: str) -> GrowRequest:
        """A failed request, accepted again (its worker resumes from its last save)."""
        request = self.get(request_id)
        if request.state != FAILED:
            raise GrowRequestError(f"{request_id} is {request.state}, not failed: only a failed request is retried")
        under_way = self.open_request()
        if under_way is not None:
            raise GrowRequestError(f"{under_way.id} is under way: one request at a time")
        request.state, request.message = ACCEPTED, "training resumes"
        return request

    def grew(self, member: int) -> GrowRequest | None:
        """The request that added ``member`` (None: a member grown before this selector started)."""
        return next((r for r in self.requests if r.state == ADDED and r.member == member), None)
