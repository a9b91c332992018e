"""The control-period contract: a committee acts at the period its members were trained at.

A policy trained at 0.05 s per step and run at 50 Hz sees its world move 2.5 times slower than it learned it,
so a deployment's rate must match. The committee records the period (``control_period_s`` in committee.yaml,
and in the ONNX metadata pacman-export writes); a committee written before the field takes its family's.
The sim node and the robot bridge check their ``rate_hz`` against it at configure.
"""

from __future__ import annotations

from pacman_ros.committee.manifest import Manifest
from pacman_ros.tasks.registry import get_family

RATE_TOLERANCE = 0.01  # a rate more than 1 % off 1 / period is refused


def control_period(manifest: Manifest) -> float | None:
    """Seconds per control step of the committee's members: the manifest's, else its family's (None: unknown)."""
    if manifest.control_period_s is not None:
        return manifest.control_period_s
    return get_family(manifest.family).control_period_s


def rate_problem(rate_hz: float, period_s: float | None, of: str = "the committee's control period") -> str:
    """Why ``rate_hz`` does not fit a committee trained at ``period_s`` ("" where it does, or the period is unknown)."""
    if period_s is None:
        return ""
    trained_hz = 1.0 / period_s
    if abs(rate_hz - trained_hz) <= RATE_TOLERANCE * trained_hz:
        return ""
    return (
        f"rate_hz {rate_hz:g} is {abs(rate_hz / trained_hz - 1):.0%} off {of} {period_s:g} s "
        f"({trained_hz:g} Hz): expected within {RATE_TOLERANCE:.0%} "
        "(or set allow_rate_mismatch: true)"
    )
