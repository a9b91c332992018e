"""Standard ROS messages read value by value: the kinds of message the robot ground reads, their fields, the
reader of one slice of a topic, and the errors and per-value settings the ground shares. The observation itself
(the order of its slices, the terms, histories and clips, its size) is ``terms``'; this module reads messages.

A message slice reads one topic of one kind of message:

- ``joint_state`` (sensor_msgs/JointState): named ``joints``, one ``field`` (position, velocity or effort),
  looked up by name in every message (joint_state_broadcaster does not guarantee the order);
- ``imu`` (sensor_msgs/Imu), ``odometry`` (nav_msgs/Odometry), ``twist`` (geometry_msgs/Twist): ``fields``
  named by their message path (``twist.twist.linear.x``). An orientation quaternion also offers ``roll``,
  ``pitch`` and ``yaw`` (fixed axes X, Y, Z, as tf2's getRPY) and ``angle_x``, ``angle_y``, ``angle_z``: the
  angle of a rotation about that one axis, 2 atan2(q_axis, q_w), which a planar robot (HalfCheetah's rooty)
  keeps through more than a quarter turn where pitch folds back at +-pi/2.

Each value becomes ``raw * scale + offset`` (one number for the whole slice, or one per value). ``parse_slice``
reads a slice's message keys (``SLICE_KEYS``; ``terms.parse_term`` reads the rest), ``Slice`` reads it from a
message (the observation's slices and the safe behaviour's joint readings), ``field_reader`` one field (the task
stream's too). ``LayoutError`` is a params file's refusal anywhere in the ground, ``SampleError`` and
``MissingValueError`` a message's; ``numbers`` and ``names`` read per-value settings and lists of names.
Messages are read by attribute, so this module needs neither rclpy nor the message packages.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

JOINT_STATE, IMU, ODOMETRY, TWIST = "joint_state", "imu", "odometry", "twist"
JOINT_FIELDS = ("position", "velocity", "effort")
SLICE_KEYS = ("type", "topic", "joints", "field", "fields", "scale", "offset")  # observation.<slice>.<key>

_XYZ = ("x", "y", "z")
_QUATERNION = ("x", "y", "z", "w", "roll", "pitch", "yaw", "angle_x", "angle_y", "angle_z")


def _vector(prefix: str) -> list[str]:
    return [f"{prefix}.{axis}" for axis in _XYZ]


def _quaternion(prefix: str) -> list[str]:
    return [f"{prefix}.{part}" for part in _QUATERNION]


MESSAGE_TYPES = {
    JOINT_STATE: "sensor_msgs/msg/JointState",
    IMU: "sensor_msgs/msg/Imu",
    ODOMETRY: "nav_msgs/msg/Odometry",
    TWIST: "geometry_msgs/msg/Twist",
}
"""The ROS type each kind of slice reads (as ``ros2 topic list -t`` spells it)."""

FIELDS: dict[str, tuple[str, ...]] = {
    IMU: (*_quaternion("orientation"), *_vector("angular_velocity"), *_vector("linear_acceleration")),
    ODOMETRY: (
        *_vector("pose.pose.position"),
        *_quaternion("pose.pose.orientation"),
        *_vector("twist.twist.linear"),
        *_vector("twist.twist.angular"),
    ),
    TWIST: (*_vector("linear"), *_vector("angular")),
}
"""The scalar fields a slice of each kind (but joint_state) may name."""


class LayoutError(ValueError):
    """A section the bridge cannot work with (an observation, a command, a safe behaviour, a task stream's
    mapping); the message names the key."""


class SampleError(ValueError):
    """A message the ground cannot read (a joint missing, a field too short, not a number); names what."""


class MissingValueError(SampleError):
    """A message without a value the ground reads (a joint, a field's entries): the next one will lack it too."""


def _euler(q: Any) -> tuple[float, float, float]:
    """Roll, pitch, yaw of a quaternion (fixed axes X, Y, Z: tf2's Matrix3x3::getRPY)."""
    x, y, z, w = q.x, q.y, q.z, q.w
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


_DERIVED: dict[str, Callable[[Any], float]] = {
    "roll": lambda q: _euler(q)[0],
    "pitch": lambda q: _euler(q)[1],
    "yaw": lambda q: _euler(q)[2],
    "angle_x": lambda q: 2.0 * math.atan2(q.x, q.w),
    "angle_y": lambda q: 2.0 * math.atan2(q.y, q.w),
    "angle_z": lambda q: 2.0 * math.atan2(q.z, q.w),
}


def field_reader(path: str) -> Callable[[Any], float]:
    """A function reading one scalar field (message path, or a quaternion's derived angle) from a message."""
    *parents, last = path.split(".")
    derived = _DERIVED.get(last)

    def read(msg: Any) -> float:
        for name in parents:
            msg = getattr(msg, name)
        return float(derived(msg) if derived is not None else getattr(msg, last))

    return read


def numbers(value: Any, size: int, where: str, default: float, finite: bool = True) -> np.ndarray:
    """A per-value setting (a scale, an offset, a limit): absent (the default), one number for every value, or
    one per value. NaN is always refused; infinities only where ``finite`` (a limit may be unbounded)."""
    if value is None:
        return np.full(size, default)
    values = [value] if isinstance(value, (int, float)) and not isinstance(value, bool) else value
    if not isinstance(values, (list, tuple)) or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in values
    ):
        raise LayoutError(f"{where}: expected a number or a list of numbers; got {value!r}")
    out = np.array(values, dtype=np.float64)
    if out.size == 1:
        out = np.full(size, out[0])
    bad = ~np.isfinite(out) if finite else np.isnan(out)
    if out.size != size or np.any(bad):
        kind = "finite numbers" if finite else "numbers"
        raise LayoutError(f"{where}: expected 1 or {size} {kind} (one per value); got {list(values)}")
    return out


def names(value: Any, refusal: str, twice: str) -> tuple[str, ...]:
    """A non-empty list of distinct, non-empty names (joints, fields, slices); else LayoutError: ``refusal`` and the
    value (``command.joints: expected ...; got 3``), or ``twice`` and the list for a name given twice."""
    if not isinstance(value, (list, tuple)) or not value or not all(isinstance(v, str) and v for v in value):
        raise LayoutError(f"{refusal}; got {value!r}")
    if len(set(value)) != len(value):
        raise LayoutError(f"{twice}: {list(value)}")
    return tuple(value)


def _names(value: Any, where: str) -> tuple[str, ...]:
    return names(value, f"{where}: expected a non-empty list of names", f"{where}: names a value twice")


@dataclass(frozen=True)
class Slice:
    """The named joints or fields of one topic's messages, scaled and offset."""

    name: str
    kind: str
    topic: str
    values: tuple[str, ...]  # joint names (joint_state) or field paths (the other kinds)
    field: str  # joint_state: position, velocity or effort; "" for the other kinds
    scale: np.ndarray
    offset: np.ndarray
    _index: dict[tuple[str, ...], np.ndarray] = dataclasses.field(default_factory=dict, compare=False, repr=False)

    @property
    def size(self) -> int:
        return len(self.values)

    @cached_property
    def _readers(self) -> tuple[Callable[[Any], float], ...]:
        return tuple(field_reader(path) for path in self.values)

    def read(self, msg: Any) -> np.ndarray:
        """This slice's values from one message of its topic; SampleError naming what is missing or not finite."""
        if self.kind == JOINT_STATE:
            raw = self._joint_values(msg)
        else:
            raw = np.array([read(msg) for read in self._readers], dtype=np.float64)
        if not np.isfinite(raw).all():
            bad = [v for v, x in zip(self.values, raw, strict=True) if not math.isfinite(x)]
            raise SampleError(f"{self.topic}: {self.field + ' of ' if self.field else ''}{', '.join(bad)} not finite")
        return raw * self.scale + self.offset

    def _joint_values(self, msg: Any) -> np.ndarray:
        names = tuple(msg.name)
        column = getattr(msg, self.field)
        if len(column) < len(names):
            raise MissingValueError(
                f"{self.topic}: the JointState has {len(names)} names but {len(column)} {self.field} values"
            )
        return np.asarray(column, dtype=np.float64)[self._joint_index(names)]

    def _joint_index(self, names: tuple[str, ...]) -> np.ndarray:
        """Where this slice's joints are in a JointState naming ``names`` (a driver keeps one order: the last
        one's index is kept)."""
        index = self._index.get(names)
        if index is not None:
            return index
        where = {name: i for i, name in enumerate(names)}
        missing = [j for j in self.values if j not in where]
        if missing:
            raise MissingValueError(
                f"{self.topic}: no joint {', '.join(missing)} in the JointState (it has {list(names)})"
            )
        index = np.array([where[j] for j in self.values], dtype=np.intp)
        self._index.clear()
        self._index[names] = index
        return index


def parse_slice(name: str, spec: Mapping[str, Any]) -> Slice:
    """One message slice from its keys (``observation.<name>.<key>`` of ``SLICE_KEYS`` in the params file)."""
    where = f"observation.{name}"
    kind = spec.get("type")
    if kind not in MESSAGE_TYPES:
        raise LayoutError(f"{where}.type is {kind!r}: expected one of {', '.join(MESSAGE_TYPES)}")
    topic = spec.get("topic")
    if not isinstance(topic, str) or not topic.strip():
        raise LayoutError(f"{where}.topic: the slice names no topic (expected e.g. joint_states or odom)")
    if kind == JOINT_STATE:
        values = _names(spec.get("joints"), f"{where}.joints")
        field = spec.get("field")
        if field not in JOINT_FIELDS:
            raise LayoutError(f"{where}.field is {field!r}: expected one of {', '.join(JOINT_FIELDS)}")
        if spec.get("fields") is not None:
            raise LayoutError(f"{where}.fields: a joint_state slice names 'joints' and one 'field'")
    else:
        values = _names(spec.get("fields"), f"{where}.fields")
        unknown = [v for v in values if v not in FIELDS[kind]]
        if unknown:
            raise LayoutError(
                f"{where}.fields: {MESSAGE_TYPES[kind]} has no field {', '.join(unknown)} "
                f"(expected some of {', '.join(FIELDS[kind])})"
            )
        if spec.get("joints") is not None or spec.get("field") is not None:
            raise LayoutError(f"{where}: a {kind} slice names 'fields', not 'joints' or 'field'")
        field = ""
    return Slice(
        name,
        str(kind),
        topic.strip(),
        values,
        str(field),
        numbers(spec.get("scale"), len(values), f"{where}.scale", 1.0),
        numbers(spec.get("offset"), len(values), f"{where}.offset", 0.0),
    )
