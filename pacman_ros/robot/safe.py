"""What the robot gets when the policy does not drive it, and how the policy takes over again.

``command.safe`` is one of:

- a constant: one number, or one per joint (the controller's order), within the limits (sent as it is);
- ``hold_position``: the joint positions measured when it took over, held (within the limits), for a position
  controller;
- ``damping``: ``effort = -kd * velocity`` joint by joint (``command.damping``: kd, one number or one per
  joint), for an effort controller; it reads the joint velocities at each tick (none, or not finite: zero).

Both measured kinds read one JointState topic of the observation, by joint name, and only what the layout
reads there (so the watchdog watches it): the positions of every controller joint for ``hold_position``,
their velocities for ``damping``.

``command.ramp_s`` (position commands): on enable, the targets blend linearly from the pose measured then to
the policy's over that many seconds (``Ramp``).

Per tick, the bridge calls ``take_over(positions)`` once when the safe behaviour starts (disable, a stale
input with ``on_stale: stop``, shutdown), then ``SafeCommand.command(velocities)`` for each command it sends.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from pacman_ros.robot.command import JOINT_TRAJECTORY, POSITION, CommandMapping
from pacman_ros.robot.layout import JOINT_STATE, LayoutError, Slice, numbers

CONSTANT, HOLD_POSITION, DAMPING = "constant", "hold_position", "damping"
BEHAVIOURS = (HOLD_POSITION, DAMPING)
SAFE_KEYS = ("safe", "damping", "ramp_s")
"""command.<key> that the safe behaviour reads (beside command.MAPPING_KEYS)."""


def read_joints(msg: Any, joints: tuple[str, ...], field: str, topic: str) -> np.ndarray:
    """One field of the named joints from a JointState, by name (SampleError naming what is missing or not
    finite)."""
    return _joint_slice(joints, field, topic).read(msg)


@lru_cache(maxsize=8)
def _joint_slice(joints: tuple[str, ...], field: str, topic: str) -> Slice:
    """One reader per joints, field and topic: the bridge reads every message of its position topic."""
    n = len(joints)
    return Slice(f"safe {field}", JOINT_STATE, topic, joints, field, np.ones(n), np.zeros(n))


def ramp(start: np.ndarray, target: np.ndarray, elapsed_s: float, ramp_s: float) -> np.ndarray:
    """``start`` blended linearly into ``target``: ``start`` at 0 s, ``target`` from ``ramp_s`` on."""
    alpha = 1.0 if ramp_s <= 0 else min(max(elapsed_s / ramp_s, 0.0), 1.0)
    return np.asarray(start, dtype=np.float64) + alpha * (np.asarray(target, dtype=np.float64) - start)


@dataclass(frozen=True)
class Ramp:
    """From the pose measured at enable to the policy's targets, over ``ramp_s`` seconds from ``started_at``."""

    start: np.ndarray
    started_at: float
    ramp_s: float

    def blend(self, target: np.ndarray, now: float) -> np.ndarray:
        return ramp(self.start, target, now - self.started_at, self.ramp_s)

    def done(self, now: float) -> bool:
        return now - self.started_at >= self.ramp_s


@dataclass(frozen=True)
class SafeBehaviour:
    """What the robot gets while the policy does not drive it, joint by joint in the controller's order."""

    kind: str  # CONSTANT, HOLD_POSITION or DAMPING
    joints: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    constant: np.ndarray  # CONSTANT: the command; else empty
    kd: np.ndarray  # DAMPING: the gains; else empty
    ramp_s: float  # 0: no ramp on enable
    joint_topic: str  # the JointState topic the measured kinds and the ramp read; "" when nothing is measured

    @property
    def needs_positions(self) -> bool:
        """Whether ``take_over`` needs the measured joint positions (hold_position) and enable the pose (ramp)."""
        return self.kind == HOLD_POSITION or self.ramp_s > 0

    @property
    def needs_velocities(self) -> bool:
        """Whether each safe command needs the joint velocities (damping)."""
        return self.kind == DAMPING

    def positions(self, msg: Any) -> np.ndarray:
        """The controller joints' positions from a JointState of ``joint_topic``."""
        return read_joints(msg, self.joints, "position", self.joint_topic)

    def velocities(self, msg: Any) -> np.ndarray:
        """The controller joints' velocities from a JointState of ``joint_topic``."""
        return read_joints(msg, self.joints, "velocity", self.joint_topic)

    def take_over(self, positions: np.ndarray | None = None) -> SafeCommand:
        """The safe command from now on; ``positions``: the joints' measured positions (hold_position needs them:
        ValueError without finite ones)."""
        held = None
        if self.kind == HOLD_POSITION:
            if positions is None:
                raise ValueError("hold_position takes over from measured joint positions; none were given")
            held = np.asarray(positions, dtype=np.float64)
            if held.shape != (len(self.joints),) or not np.all(np.isfinite(held)):
                raise ValueError(f"expected {len(self.joints)} finite joint positions; got {held.tolist()}")
            held = np.clip(held, self.lower, self.upper)
        return SafeCommand(self, held)

    def start_ramp(self, positions: np.ndarray, now: float) -> Ramp | None:
        """On enable: the ramp from the measured ``positions`` (None without ``ramp_s``)."""
        if self.ramp_s <= 0:
            return None
        start = np.asarray(positions, dtype=np.float64)
        if start.shape != (len(self.joints),) or not np.all(np.isfinite(start)):
            raise ValueError(f"expected {len(self.joints)} finite joint positions; got {start.tolist()}")
        return Ramp(np.clip(start, self.lower, self.upper), now, self.ramp_s)


@dataclass(frozen=True)
class SafeCommand:
    """The safe behaviour since one take-over."""

    behaviour: SafeBehaviour
    held: np.ndarray | None  # hold_position: the positions held

    def command(self, velocities: np.ndarray | None = None) -> np.ndarray:
        """The command to send now (controller order). Damping reads ``velocities``: missing or not finite, a
        joint gets zero effort."""
        b = self.behaviour
        if b.kind == CONSTANT:
            return b.constant
        if b.kind == HOLD_POSITION:
            assert self.held is not None
            return self.held
        v = np.zeros(len(b.joints)) if velocities is None else np.asarray(velocities, dtype=np.float64)
        if v.shape != (len(b.joints),):
            v = np.zeros(len(b.joints))
        v = np.where(np.isfinite(v), v, 0.0)
        return np.clip(-b.kd * v, b.lower, b.upper)


def check_constant_safe(mapping: CommandMapping, safe: np.ndarray) -> None:
    """LayoutError unless the constant safe command is finite and within the limits, joint by joint."""
    outside = [
        j for j, s, lo, hi in zip(mapping.joints, safe, mapping.lower, mapping.upper, strict=True) if not lo <= s <= hi
    ]
    if outside or not np.all(np.isfinite(safe)):
        raise LayoutError(f"command.safe must be finite and within command.lower..upper; not for {', '.join(outside)}")


def reading_topic(slices: Iterable[Any], joints: tuple[str, ...], field: str) -> str:
    """The first JointState topic whose slices read ``field`` of every one of ``joints`` ("" if none does)."""
    covered: dict[str, set[str]] = {}
    for s in slices:
        if s.kind == JOINT_STATE and s.field == field and getattr(s, "term", "") == "":
            covered.setdefault(s.topic, set()).update(s.values)
    return next((topic for topic, names in covered.items() if set(joints) <= names), "")


def parse_safe(spec: Mapping[str, Any], mapping: CommandMapping, slices: Iterable[Any]) -> SafeBehaviour:
    """The safe behaviour of ``command.safe`` (with ``command.damping`` and ``command.ramp_s``), for ``mapping``
    and an observation whose ``slices`` (``ObservationTerms.slices``) say which joint fields a JointState topic
    gives."""
    slices = list(slices)
    value, n = spec.get("safe"), len(mapping.joints)
    kind = value if isinstance(value, str) else CONSTANT
    if isinstance(value, str) and value not in BEHAVIOURS:
        raise LayoutError(
            f"command.safe is {value!r}: expected a number or one per joint (a constant), {' or '.join(BEHAVIOURS)}"
        )
    constant, kd, topic = np.zeros(0), np.zeros(0), ""
    if kind == CONSTANT:
        constant = numbers(value, n, "command.safe", 0.0, finite=False)
        check_constant_safe(mapping, constant)
    if spec.get("damping") is not None and kind != DAMPING:
        raise LayoutError("command.damping: only safe: damping takes damping gains")
    if kind == DAMPING:
        if mapping.mode == POSITION:
            raise LayoutError("command.safe: damping sends efforts, but command.mode is position (hold_position holds)")
        if mapping.kind == JOINT_TRAJECTORY and mapping.trajectory_field != "effort":
            raise LayoutError(f"command.safe: damping sends efforts, but command.trajectory_field is "
                              f"{mapping.trajectory_field}")  # fmt: skip
        if spec.get("damping") is None:
            raise LayoutError("command.damping: safe: damping needs the gains kd (one number, or one per joint)")
        kd = numbers(spec.get("damping"), n, "command.damping", 0.0)
        if np.any(kd < 0):
            raise LayoutError(f"command.damping: expected gains >= 0; got {spec['damping']}")
        topic = reading_topic(slices, mapping.joints, "velocity")
        if not topic:
            raise LayoutError(
                f"command.safe: damping needs the joint velocities of {', '.join(mapping.joints)}, and no joint_state "
                "slice of the observation reads them (add one with field: velocity)"
            )
    if kind == HOLD_POSITION and mapping.kind == JOINT_TRAJECTORY and mapping.trajectory_field != "positions":
        raise LayoutError(
            f"command.safe: hold_position sends positions, but command.trajectory_field is {mapping.trajectory_field}"
        )
    ramp_s = spec.get("ramp_s", 0.0)
    if isinstance(ramp_s, bool) or not isinstance(ramp_s, (int, float)) or not math.isfinite(ramp_s) or ramp_s < 0:
        raise LayoutError(f"command.ramp_s is {ramp_s!r}: expected seconds >= 0 (0: no ramp)")
    if ramp_s > 0 and mapping.mode != POSITION:
        raise LayoutError(f"command.ramp_s: a ramp blends position targets, but command.mode is {mapping.mode}")
    if kind == HOLD_POSITION or ramp_s > 0:
        topic = reading_topic(slices, mapping.joints, "position")
        if not topic:
            what = "command.safe: hold_position" if kind == HOLD_POSITION else "command.ramp_s: the ramp"
            raise LayoutError(
                f"{what} needs the joint positions of {', '.join(mapping.joints)}, and no joint_state slice of the "
                "observation reads them (add one with field: position)"
            )
    return SafeBehaviour(kind, mapping.joints, mapping.lower, mapping.upper, constant, kd, float(ramp_s), topic)
