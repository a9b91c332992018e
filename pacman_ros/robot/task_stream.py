"""A joystick or a planner as the task source: task parameters from a stream of Twist (or Joy) messages, and a
member choice that does not flip at every message.

A field mapping (``task_source:``) turns each message into the family's task parameters, one source per
parameter, ``value = raw * scale + offset`` clipped to ``lower..upper``:

- ``type: twist`` (geometry_msgs/Twist, e.g. ``cmd_vel``) or ``twist_stamped`` (geometry_msgs/TwistStamped):
  ``params: [linear.x, linear.y, angular.z]``, the message's fields;
- ``type: joy`` (sensor_msgs/Joy): ``axes: [1, 0, 3]``, the axes' indices.

``StickySelector`` chooses the member: the current one keeps the task while the task stays within its ball
(the committee's epsilon) plus ``hysteresis``; once it leaves, a switch to the nearest member waits until that
choice has held for ``dwell_s`` seconds (the caller passes the time: no clock here). The distances to the
members' representatives come from the committee's cover (``pacman_ros.committee.cover.pairwise_distance``,
the one definition of "within the ball"); the task parameters themselves follow every message.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pacman_ros.robot.layout import FIELDS, TWIST, LayoutError, MissingValueError, SampleError, field_reader, numbers

TWIST_STAMPED, JOY = "twist_stamped", "joy"
SOURCE_TYPES = {
    TWIST: "geometry_msgs/msg/Twist",
    TWIST_STAMPED: "geometry_msgs/msg/TwistStamped",
    JOY: "sensor_msgs/msg/Joy",
}
"""The ROS type of each kind of task source."""
TASK_SOURCE_KEYS = ("type", "topic", "params", "axes", "scale", "offset", "lower", "upper")
"""task_source.<key>."""
SELECTOR_KEYS = ("hysteresis", "dwell_s")
DWELL_SLACK_S = 1e-9  # a dwell of 0.3 s at 50 Hz ends at the 15th message, not at the 16th by rounding


@dataclass(frozen=True)
class TaskSource:
    """Task parameters from one message of a Twist, TwistStamped or Joy topic."""

    kind: str
    topic: str
    fields: tuple[str, ...]  # twist: the message paths (twist_stamped: under twist.); joy: ()
    axes: tuple[int, ...]  # joy: the axes' indices; else ()
    scale: np.ndarray
    offset: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @property
    def size(self) -> int:
        return len(self.axes) if self.kind == JOY else len(self.fields)

    def params(self, msg: Any) -> np.ndarray:
        """The task parameters of one message (SampleError naming an axis it lacks, or a value not finite; the caller
        names the topic, resolved in its namespace)."""
        if self.kind == JOY:
            axes = list(msg.axes)
            missing = [str(i) for i in self.axes if i >= len(axes)]
            if missing:
                raise MissingValueError(f"the Joy has {len(axes)} axes, no axis {', '.join(missing)}")
            raw = np.array([axes[i] for i in self.axes], dtype=np.float64)
        else:
            prefix = "twist." if self.kind == TWIST_STAMPED else ""
            raw = np.array([field_reader(prefix + f)(msg) for f in self.fields], dtype=np.float64)
        if not np.all(np.isfinite(raw)):
            raise SampleError(f"a task value is not finite ({raw.tolist()})")
        return np.clip(raw * self.scale + self.offset, self.lower, self.upper)


def parse_task_source(spec: Mapping[str, Any], param_dim: int) -> TaskSource:
    """The field mapping of ``task_source:`` for a family of ``param_dim`` task parameters."""
    where = "task_source"
    kind = spec.get("type", TWIST)
    if kind not in SOURCE_TYPES:
        raise LayoutError(f"{where}.type is {kind!r}: expected one of {', '.join(SOURCE_TYPES)}")
    if param_dim < 1:
        raise LayoutError(f"{where}: the committee's family has no task parameters to take from {kind}")
    topic = spec.get("topic", "cmd_vel" if kind != JOY else "joy")
    if not isinstance(topic, str) or not topic.strip():
        raise LayoutError(f"{where}.topic: expected a topic name; got {topic!r}")
    fields: tuple[str, ...] = ()
    axes: tuple[int, ...] = ()
    if kind == JOY:
        if spec.get("params") is not None:
            raise LayoutError(f"{where}.params: a joy source names axes (axes: [1, 0]), not fields")
        value = spec.get("axes")
        if (
            not isinstance(value, (list, tuple))
            or not value
            or not all(isinstance(i, int) and not isinstance(i, bool) and i >= 0 for i in value)
        ):
            raise LayoutError(f"{where}.axes: expected the Joy axes' indices, one per task parameter; got {value!r}")
        axes = tuple(value)
    else:
        if spec.get("axes") is not None:
            raise LayoutError(f"{where}.axes: a {kind} source names fields (params: [linear.x]), not axes")
        value = spec.get("params")
        if not isinstance(value, (list, tuple)) or not value or not all(isinstance(f, str) for f in value):
            raise LayoutError(f"{where}.params: expected the {kind}'s fields, one per task parameter; got {value!r}")
        unknown = [f for f in value if f not in FIELDS[TWIST]]
        if unknown:
            raise LayoutError(
                f"{where}.params: a Twist has no field {', '.join(unknown)} "
                f"(expected some of {', '.join(FIELDS[TWIST])})"
            )
        fields = tuple(value)
    n = len(axes or fields)
    if n != param_dim:
        key = "axes" if kind == JOY else "params"
        raise LayoutError(f"{where}.{key} gives {n} values, but the committee's family has {param_dim} task parameters")
    lower = numbers(spec.get("lower"), n, f"{where}.lower", -np.inf, finite=False)
    upper = numbers(spec.get("upper"), n, f"{where}.upper", np.inf, finite=False)
    if np.any(lower > upper):
        raise LayoutError(f"{where}.lower is above {where}.upper")
    return TaskSource(
        str(kind),
        topic.strip(),
        fields,
        axes,
        numbers(spec.get("scale"), n, f"{where}.scale", 1.0),
        numbers(spec.get("offset"), n, f"{where}.offset", 0.0),
        lower,
        upper,
    )


class StickySelector:
    """The member that serves a stream of tasks, with hysteresis and a dwell (the caller's clock, in seconds)."""

    def __init__(self, epsilon: float, hysteresis: float = 0.0, dwell_s: float = 0.0) -> None:
        for name, value, least in (
            ("epsilon", epsilon, "> 0"),
            ("hysteresis", hysteresis, ">= 0"),
            ("dwell_s", dwell_s, ">= 0"),
        ):
            number = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            if not number or value < 0 or (least == "> 0" and value == 0):
                raise LayoutError(f"{name} is {value!r}: expected a finite number {least}")
        self.epsilon, self.hysteresis, self.dwell_s = float(epsilon), float(hysteresis), float(dwell_s)
        self.member: int | None = None
        self.pending: int | None = None  # the nearest member while the current one is out of its band
        self.pending_since = 0.0
        self.switches = 0  # member changes after the first choice

    def reset(self) -> None:
        """Forget the current member: the next task chooses at once."""
        self.member, self.pending = None, None

    def choose(self, distances: Sequence[float] | np.ndarray, now: float) -> int:
        """The member for a task at ``distances`` from each member's representative, at time ``now`` (s)."""
        d = np.asarray(distances, dtype=np.float64)
        if d.ndim != 1 or d.size == 0 or not np.all(np.isfinite(d)):
            raise ValueError(f"expected one finite distance per member; got {d.tolist()}")
        nearest = int(np.argmin(d))  # ties to the lowest index, as the cover's select_member
        if self.member is None or self.member >= d.size:
            self.member, self.pending = nearest, None
            return nearest
        if d[self.member] <= self.epsilon + self.hysteresis or nearest == self.member:
            self.pending = None
            return self.member
        if self.pending != nearest or now < self.pending_since:
            self.pending, self.pending_since = nearest, now
        if now - self.pending_since >= self.dwell_s - DWELL_SLACK_S:
            self.member, self.pending = nearest, None
            self.switches += 1
        return self.member
