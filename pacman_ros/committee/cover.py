"""Epsilon-parameter covers: distances, coverage of a set of representatives, member selection.

Everything else in the committee package produces representatives; this file is the single
definition of what "task i is covered by member k" means (distance <= epsilon), so that the
clustering tools, the manifest loader and the ROS selector can never disagree about it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

Norm = Literal["linf", "l2"]
NORMS: tuple[str, ...] = get_args(Norm)


def check_norm(norm: str) -> Norm:
    """Return ``norm`` if it is a known norm; ValueError naming the known ones otherwise."""
    if norm not in NORMS:
        raise ValueError(f"norm must be one of {', '.join(NORMS)}; got {norm!r}")
    return norm  # type: ignore[return-value]


def as_points(x: np.ndarray, name: str = "params", dim: int | None = None) -> np.ndarray:
    """Validate an (n, d) array of finite numbers and return it as float64.

    Shared by every entry point so bad input fails early with the same message.
    """
    arr = np.asarray(x)
    if arr.ndim != 2 or arr.shape[1] < 1:
        raise ValueError(f"{name} must be a 2-D array of shape (n, d) with d >= 1; got shape {arr.shape}")
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise ValueError(f"{name} must hold numbers; got dtype {arr.dtype}")
    if dim is not None and arr.shape[1] != dim:
        raise ValueError(f"{name} must have {dim} columns (the parameter dimension); got {arr.shape[1]}")
    arr = arr.astype(np.float64, copy=False)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return arr


def check_epsilon(epsilon: float) -> float:
    """Epsilon must be a finite positive number: a zero radius covers nothing useful."""
    eps = float(epsilon)
    if not np.isfinite(eps) or eps <= 0.0:
        raise ValueError(f"epsilon must be a finite number > 0; got {epsilon!r}")
    return eps


def pairwise_distance(a: np.ndarray, b: np.ndarray, norm: Norm = "linf") -> np.ndarray:
    """Distances between the rows of ``a`` (n, d) and ``b`` (m, d), shape (n, m).

    Computed in row blocks so that n x m x d never has to fit in memory at once.
    """
    norm = check_norm(norm)
    a = as_points(a, "a")
    b = as_points(b, "b", dim=a.shape[1])
    out = np.empty((a.shape[0], b.shape[0]))
    block = max(1, (1 << 22) // max(1, b.shape[0] * a.shape[1]))
    for start in range(0, a.shape[0], block):
        # Direct differences (not the |a|^2 - 2ab + |b|^2 trick): exact zeros and no cancellation.
        diff = a[start : start + block, None, :] - b[None, :, :]
        if norm == "linf":
            out[start : start + block] = np.abs(diff).max(axis=2)
        else:
            out[start : start + block] = np.sqrt(np.einsum("nmd,nmd->nm", diff, diff))
    return out


@dataclass
class Cover:
    """The result of covering a set of tasks with K representatives."""

    representatives: np.ndarray  # (K, d) float64: the members' centres in parameter space
    epsilon: float  # cover radius: task i is in cluster k iff ||theta_i - c_k|| <= epsilon
    norm: Norm  # "linf" (the paper's default) or "l2"
    memberships: list[list[int]]  # per member, sorted indices of the tasks within epsilon (clusters overlap)
    uncovered: list[int]  # sorted indices of tasks no representative covers; reported, never reassigned
    coverage: float  # fraction of tasks covered, in [0, 1]

    @property
    def k(self) -> int:
        """Number of members."""
        return int(self.representatives.shape[0])

    @property
    def covered(self) -> int:
        """Number of tasks covered by at least one member (derived, so it cannot go stale)."""
        members = set().union(*self.memberships) if self.memberships else set()
        return len(members)


def evaluate_cover(params: np.ndarray, representatives: np.ndarray, epsilon: float, norm: Norm = "linf") -> Cover:
    """Coverage, overlapping memberships and uncovered tasks of ``representatives`` on ``params``."""
    params = as_points(params)
    reps = as_points(representatives, "representatives", dim=params.shape[1])
    eps = check_epsilon(epsilon)
    inside = pairwise_distance(params, reps, norm) <= eps  # (n, K)
    covered = inside.any(axis=1)
    n = params.shape[0]
    return Cover(
        representatives=reps.copy(),
        epsilon=eps,
        norm=check_norm(norm),
        memberships=[np.flatnonzero(inside[:, k]).tolist() for k in range(reps.shape[0])],
        uncovered=np.flatnonzero(~covered).tolist(),
        coverage=float(covered.sum() / n) if n else 0.0,
    )


@dataclass(frozen=True)
class Selection:
    """Which member serves a task, and whether the task lies inside the cover."""

    member: int  # index of the nearest representative
    distance: float  # distance from the task's parameters to that representative
    covered: bool  # distance <= epsilon; False means "out of cover", to be flagged, not hidden


def select_member(theta: np.ndarray, representatives: np.ndarray, epsilon: float, norm: Norm = "linf") -> Selection:
    """Map one task's parameters to the nearest member (ties go to the lowest index)."""
    reps = as_points(representatives, "representatives")
    vec = np.asarray(theta, dtype=np.float64) if _is_numeric(theta) else None
    if vec is None or vec.ndim != 1 or vec.shape[0] != reps.shape[1]:
        got = f"shape {vec.shape}" if vec is not None else _kind(theta)
        raise ValueError(f"task parameters must be a vector of length {reps.shape[1]}; got {got}")
    if not np.all(np.isfinite(vec)):
        raise ValueError("task parameters must be finite (no NaN or inf)")
    eps = check_epsilon(epsilon)
    dist = pairwise_distance(vec[None, :], reps, norm)[0]
    member = int(np.argmin(dist))
    return Selection(member=member, distance=float(dist[member]), covered=bool(dist[member] <= eps))


def _is_numeric(x: object) -> bool:
    """True if ``x`` converts to a numeric (not string/object) array."""
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError):
        return False
    return np.issubdtype(arr.dtype, np.number) and not np.issubdtype(arr.dtype, np.complexfloating)


def _kind(x: object) -> str:
    """What a non-numeric theta is, for the refusal: its shape when numpy can tell one, else its type.

    A ragged list has no shape (numpy refuses to build it), so the message must not ask numpy for one.
    """
    try:
        return f"shape {np.shape(x)}, dtype {np.asarray(x).dtype}"
    except (TypeError, ValueError):
        return f"a ragged or non-numeric {type(x).__name__}"
