"""The observation a committee acts on: what a trained policy's observation holds, value by value, parsed from the
params file's ``observation:`` and assembled one way for training and for the robot. This module owns the
observation (its slices in order, each slice's terms, histories and clips, its size, which topic carries which
kind of message); ``layout`` reads the messages.

The observation is an ordered list of slices (``observation.slices``). Beside a message slice of ``layout`` (the
named fields of a JointState, an Imu, an Odometry or a Twist), a slice can be:

- ``type: last_action``: the action the robot was last sent, as the policy gave it (policy order, before the
  command's scale and offset); zeros at start and after a reset;
- ``type: task``: the task parameters (a velocity command), anywhere in the vector;
- ``term: projected_gravity`` on an ``imu`` or ``odometry`` slice: gravity in the base frame from the message's
  orientation, ``R(q)^T (0, 0, -1)`` ((0, 0, -1) when level);
- a ``joint_state`` slice of positions with ``offset: default_pose``: each joint's position less its default
  (``pose``), ``(q - q_default) * scale``.

Each value is ``(raw - reference) * scale + offset`` (the reference is the default pose, else zero), then
clipped to the slice's ``clip: [low, high]``. ``history: N`` (on one slice, or on the whole observation) holds
the last N frames, ``order: oldest_first`` (the default) or ``newest_first``; before N frames have come (at
start, after ``reset()``) the first frame stands in for the ones before it. A whole-observation history stacks
whole frames; a slice's history stacks that slice's frames in its place (Isaac Lab's group
``history_length`` is a history on every slice).

Two ways in, one result: ``ObservationBuilder`` (the bridge's, stateful: the frames since the last reset) and
the pure ``read_frame`` + ``observation`` (a training environment's), which the builder calls itself.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from pacman_ros.robot.layout import (
    IMU,
    JOINT_STATE,
    MESSAGE_TYPES,
    ODOMETRY,
    SLICE_KEYS,
    LayoutError,
    SampleError,
    Slice,
    names,
    numbers,
    parse_slice,
)
from pacman_ros.robot.pose import DEFAULT_POSE

LAST_ACTION, TASK = "last_action", "task"
INTERNAL = (LAST_ACTION, TASK)
"""Slice types read from no topic: the caller gives them at each frame."""
PROJECTED_GRAVITY = "projected_gravity"
DERIVED_TERMS = (PROJECTED_GRAVITY,)
"""What ``term:`` may name on a message slice."""
OLDEST_FIRST, NEWEST_FIRST = "oldest_first", "newest_first"
ORDERS = (OLDEST_FIRST, NEWEST_FIRST)
ORIENTATIONS = {IMU: "orientation", ODOMETRY: "pose.pose.orientation"}
"""Where each kind of message keeps the base's orientation (the others have none)."""
TERM_KEYS = (*SLICE_KEYS, "term", "history", "order", "clip")
"""observation.<slice>.<key>: a message slice's (``layout.SLICE_KEYS``) and the terms' own."""
OBSERVATION_KEYS = ("slices", "history", "order")
"""observation.<key> beside the slices."""
GRAVITY_VALUES = ("gravity.x", "gravity.y", "gravity.z")


class TermInputError(ValueError):
    """A task or last action of the wrong size, or not finite, given to a frame."""


def projected_gravity(q: Any) -> np.ndarray:
    """Gravity's direction in the base frame, ``R(q)^T (0, 0, -1)``, for an orientation quaternion (x, y, z, w)
    that rotates base to world (ROS's convention). SampleError for a quaternion of zero or non-finite norm."""
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(norm) or norm < 1e-9:
        raise SampleError(f"orientation ({x}, {y}, {z}, {w}) is not a rotation (norm {norm})")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    # The third row of R(q), negated: R^T e_z is R's third row.
    return -np.array([2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)])


def _attr(msg: Any, path: str) -> Any:
    for name in path.split("."):
        msg = getattr(msg, name)
    return msg


@dataclass(frozen=True)
class Term:
    """One slice of the observation: its values at one frame, and how many frames of them it holds."""

    name: str
    kind: str  # a message kind of layout.MESSAGE_TYPES (read from ``topic``), or last_action / task
    topic: str  # "" for last_action and task
    term: str  # "" (the named joints or fields) or projected_gravity
    values: tuple[str, ...]  # joint names, field paths, or labels (gravity.x, last_action[0], task[0])
    field: str  # joint_state: position, velocity or effort; "" for the other kinds
    scale: np.ndarray
    offset: np.ndarray
    reference: np.ndarray  # subtracted before the scale: the default pose (offset: default_pose), else zeros
    low: np.ndarray  # clip
    high: np.ndarray
    history: int  # frames held (1: the newest only)
    order: str  # OLDEST_FIRST or NEWEST_FIRST
    source: Slice | None = None  # what reads the raw values of a joint_state or fields slice

    @property
    def frame_size(self) -> int:
        return len(self.values)

    @property
    def size(self) -> int:
        return self.frame_size * self.history

    def _raw(self, msg: Any) -> np.ndarray:
        if self.term == PROJECTED_GRAVITY:
            return projected_gravity(_attr(msg, ORIENTATIONS[self.kind]))
        if self.source is None:
            raise SampleError(f"observation.{self.name}: a {self.kind} slice reads no message")
        return self.source.read(msg)

    @cached_property
    def _clipped(self) -> bool:
        return bool(np.isfinite(self.low).any() or np.isfinite(self.high).any())

    def finish(self, raw: np.ndarray) -> np.ndarray:
        """Reference, scale, offset and clip applied to raw values."""
        values = (raw - self.reference) * self.scale + self.offset
        return np.clip(values, self.low, self.high) if self._clipped else values

    def read(self, msg: Any) -> np.ndarray:
        """This slice's values of one frame from a message of its topic (SampleError naming what is wrong)."""
        return self.finish(self._raw(msg))


@dataclass(frozen=True)
class ObservationTerms:
    """The slices in observation order, and the whole observation's history."""

    slices: tuple[Term, ...]
    history: int
    order: str
    action_dim: int
    param_dim: int

    @property
    def frame_size(self) -> int:
        return sum(s.size for s in self.slices)

    @property
    def size(self) -> int:
        return self.frame_size * self.history

    @property
    def horizon(self) -> int:
        """How many frames the newest observation depends on (what a builder keeps)."""
        return self.history + max(s.history for s in self.slices) - 1

    def sizes(self) -> str:
        """Every slice's size, for a refusal: ``joint_pos 12, last_action 12`` (and the history's factor)."""
        parts = ", ".join(f"{s.name} {s.size}" for s in self.slices)
        return parts if self.history == 1 else f"{parts}; times a history of {self.history}"

    def check_size(self, expected: int, whose: str) -> None:
        """LayoutError unless the observation has exactly ``expected`` values (the committee's observation size)."""
        if self.size != expected:
            raise LayoutError(
                f"the observation layout gives {self.size} values ({self.sizes()}), but {whose} observation has "
                f"{expected}"
            )

    @property
    def topics(self) -> dict[str, str]:
        """Each topic the observation reads -> the kind of message on it."""
        return {s.topic: s.kind for s in self.slices if s.topic}

    def read(self, topic: str, msg: Any) -> dict[str, np.ndarray]:
        """The values of every slice of ``topic`` from one of its messages (SampleError if it cannot be read)."""
        return {s.name: s.read(msg) for s in self.slices if s.topic == topic}

    def internal(self, task: Any = None, last_action: Any = None) -> dict[str, np.ndarray]:
        """The values of the task and last_action slices (TermInputError for a vector of the wrong size)."""
        out = {}
        for s in self.slices:
            if s.kind == TASK:
                out[s.name] = s.finish(self._vector(task, self.param_dim, "task parameters"))
            elif s.kind == LAST_ACTION:
                out[s.name] = s.finish(self._vector(last_action, self.action_dim, "last action"))
        return out

    @staticmethod
    def _vector(value: Any, size: int, what: str) -> np.ndarray:
        if value is None:
            raise TermInputError(f"the observation has a slice of the {what}, and none was given")
        vec = np.asarray(value, dtype=np.float64).reshape(-1)
        if vec.shape != (size,) or not np.isfinite(vec).all():
            raise TermInputError(f"expected {size} finite values for the {what}; got {vec.tolist()}")
        return vec


def read_frame(
    terms: ObservationTerms, messages: Mapping[str, Any], task: Any = None, last_action: Any = None
) -> dict[str, np.ndarray]:
    """One frame: every slice's values from the newest message of each topic, the task and the last action.

    SampleError (a subclass of ValueError) when a topic has no message or one cannot be read; TermInputError
    for a task or action of the wrong size."""
    frame = terms.internal(task, last_action)
    for topic in terms.topics:
        if topic not in messages or messages[topic] is None:
            raise SampleError(f"{topic}: no message yet")
        frame.update(terms.read(topic, messages[topic]))
    return frame


def _window(items: Sequence[Any], n: int, order: str) -> list[Any]:
    """The last ``n`` of ``items`` in ``order``, the first item standing in for those before it."""
    last = list(items[-n:])
    window = [items[0]] * (n - len(last)) + last
    return window[::-1] if order == NEWEST_FIRST else window


def _frame_vector(terms: ObservationTerms, frames: Sequence[Mapping[str, np.ndarray]]) -> np.ndarray:
    """The slices' part of the observation at the newest of ``frames`` (each slice with its own history)."""
    parts = [np.concatenate(_window([f[s.name] for f in frames], s.history, s.order)) for s in terms.slices]
    return np.concatenate(parts)


def observation(terms: ObservationTerms, frames: Sequence[Mapping[str, np.ndarray]]) -> np.ndarray:
    """The observation at the newest of ``frames`` (``read_frame``'s, oldest first, since the last reset or
    start: its first frame stands in for those before it). Only the last ``terms.horizon`` frames matter."""
    frames = list(frames)[-terms.horizon :]
    if not frames:
        raise ValueError("an observation needs at least one frame")
    if terms.history == 1:
        return _frame_vector(terms, frames)
    n = len(frames)
    # The whole observation's frame at each of the last ``history`` instants, each from the frames up to it.
    ends = _window(list(range(n)), terms.history, terms.order)
    return np.concatenate([_frame_vector(terms, frames[: i + 1]) for i in ends])


class ObservationBuilder:
    """The observation, frame by frame, for a caller that sends each action it records and resets at an episode's
    start. The history belongs to the builder (the bridge's), not to the committee's member: a member switch
    keeps it, only ``reset()`` clears it. Always the same vector as ``observation(terms, frames)``."""

    def __init__(self, terms: ObservationTerms) -> None:
        self.terms = terms
        self.frames: deque[dict[str, np.ndarray]] = deque(maxlen=terms.horizon)
        self.last_action = np.zeros(terms.action_dim)

    def record_action(self, action: Any) -> None:
        """The action (the policy's, before scale and offset) whose command was just sent."""
        self.last_action = ObservationTerms._vector(action, self.terms.action_dim, "last action").copy()

    def reset(self) -> None:
        """Start again: the next frame fills the history, the last action is zero."""
        self.frames.clear()
        self.last_action = np.zeros(self.terms.action_dim)

    def build(self, messages: Mapping[str, Any], task: Any = None, last_action: Any = None) -> np.ndarray:
        """The observation from the newest message of each topic (``last_action`` None: the recorded one)."""
        action = self.last_action if last_action is None else last_action
        return self.push(read_frame(self.terms, messages, task, action))

    def push(self, frame: Mapping[str, np.ndarray]) -> np.ndarray:
        """The observation after one more frame (every slice's values, as ``read_frame`` gives them)."""
        missing = [s.name for s in self.terms.slices if s.name not in frame]
        if missing:
            raise ValueError(f"the frame lacks the slices {', '.join(missing)}")
        self.frames.append({s.name: np.array(frame[s.name], dtype=np.float64) for s in self.terms.slices})
        return observation(self.terms, self.frames)


def _history(value: Any, where: str) -> int:
    if value is None:
        return 1
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise LayoutError(f"{where}.history is {value!r}: expected a whole number of frames >= 1 (1: no history)")
    return value


def _order(value: Any, where: str, default: str) -> str:
    if value is None:
        return default
    if value not in ORDERS:
        raise LayoutError(f"{where}.order is {value!r}: expected one of {', '.join(ORDERS)}")
    return str(value)


def _clip(value: Any, size: int, where: str) -> tuple[np.ndarray, np.ndarray]:
    if value is None:
        return np.full(size, -np.inf), np.full(size, np.inf)
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise LayoutError(f"{where}.clip: expected [low, high]; got {value!r}")
    low = numbers(value[0], size, f"{where}.clip low", -np.inf, finite=False)
    high = numbers(value[1], size, f"{where}.clip high", np.inf, finite=False)
    if np.any(low > high):
        raise LayoutError(f"{where}.clip: low {value[0]} is above high {value[1]}")
    return low, high


def _refuse_keys(spec: Mapping[str, Any], keys: Sequence[str], where: str, why: str) -> None:
    given = [k for k in keys if spec.get(k) is not None]
    if given:
        raise LayoutError(f"{where}.{given[0]}: {why}")


def parse_term(
    name: str,
    spec: Mapping[str, Any],
    *,
    action_dim: int,
    param_dim: int,
    default_pose: Mapping[str, float] | None = None,
    order: str = OLDEST_FIRST,
) -> Term:
    """One slice from its keys (``observation.<name>.<key>``); ``order`` is the observation's default order."""
    where = f"observation.{name}"
    unknown = [k for k in spec if k not in TERM_KEYS]
    if unknown:
        raise LayoutError(f"{where}.{unknown[0]}: no such key (expected some of {', '.join(TERM_KEYS)})")
    kind, term, offset_value = spec.get("type"), spec.get("term"), spec.get("offset")
    reference: np.ndarray | None = None
    source: Slice | None = None
    if kind in INTERNAL:
        size = action_dim if kind == LAST_ACTION else param_dim
        _refuse_keys(spec, ("topic", "joints", "field", "fields", "term"), where, f"a {kind} slice reads no message")
        if kind == TASK and param_dim == 0:
            raise LayoutError(f"{where}.type is task, but the committee's family has no task parameters")
        values, topic, field = tuple(f"{kind}[{i}]" for i in range(size)), "", ""
    elif term is not None:
        if term not in DERIVED_TERMS:
            raise LayoutError(f"{where}.term is {term!r}: expected one of {', '.join(DERIVED_TERMS)}")
        if kind not in ORIENTATIONS:
            has = f"a {MESSAGE_TYPES[kind]} has no orientation" if kind in MESSAGE_TYPES else f"type is {kind!r}"
            raise LayoutError(f"{where}.term: {term} needs an orientation (type imu or odometry), but {has}")
        named = spec.get("topic")
        if not isinstance(named, str) or not named.strip():
            raise LayoutError(f"{where}.topic: the slice names no topic (expected e.g. imu or odom)")
        _refuse_keys(spec, ("joints", "field", "fields"), where, f"a {term} slice reads the orientation, no fields")
        values, topic, field = GRAVITY_VALUES, named.strip(), ""
    else:
        if offset_value == DEFAULT_POSE:
            if kind != JOINT_STATE or spec.get("field") != "position":
                raise LayoutError(f"{where}.offset: default_pose applies to a joint_state slice of field position")
        base = parse_slice(
            name, {k: v for k, v in spec.items() if k in SLICE_KEYS and not (k == "offset" and v == DEFAULT_POSE)}
        )
        if offset_value == DEFAULT_POSE:
            if default_pose is None:
                raise LayoutError(f"{where}.offset is default_pose, but the file gives no default_pose")
            missing = [j for j in base.values if j not in default_pose]
            if missing:
                raise LayoutError(f"{where}.offset: default_pose has no joint {', '.join(missing)}")
            reference = np.array([default_pose[j] for j in base.values])
        values, topic, field = base.values, base.topic, base.field
        source = Slice(name, base.kind, topic, values, field, np.ones(len(values)), np.zeros(len(values)))
    n = len(values)
    if offset_value == DEFAULT_POSE:
        offset = np.zeros(n)
    else:
        offset = numbers(offset_value, n, f"{where}.offset", 0.0)
    low, high = _clip(spec.get("clip"), n, where)
    return Term(
        name=name,
        kind=str(kind),
        topic=topic,
        term=str(term or ""),
        values=values,
        field=field,
        scale=numbers(spec.get("scale"), n, f"{where}.scale", 1.0),
        offset=offset,
        reference=np.zeros(n) if reference is None else reference,
        low=low,
        high=high,
        history=_history(spec.get("history"), where),
        order=_order(spec.get("order"), where, order),
        source=source,
    )


def parse_observation(
    spec: Mapping[str, Any],
    *,
    action_dim: int,
    param_dim: int,
    default_pose: Mapping[str, float] | None = None,
) -> ObservationTerms:
    """The observation of ``observation:`` (``slices`` in order, each slice's keys under its name, and the whole
    observation's ``history`` and ``order``), for a family of ``action_dim`` actions and ``param_dim`` task
    parameters (0: none), with the file's default pose (by joint name) where a slice names it."""
    slice_names = names(
        spec.get("slices"),
        "observation.slices: expected the names of the slices, in order",
        "observation.slices names a slice twice",
    )
    clash = [n for n in slice_names if n in OBSERVATION_KEYS]
    if clash:
        raise LayoutError(f"observation.slices: {clash[0]!r} is a key of observation, not a slice name")
    order = _order(spec.get("order"), "observation", OLDEST_FIRST)
    slices = tuple(
        parse_term(
            name,
            spec.get(name) or {},
            action_dim=action_dim,
            param_dim=param_dim,
            default_pose=default_pose,
            order=order,
        )
        for name in slice_names
    )
    kinds: dict[str, Term] = {}
    for s in slices:
        if not s.topic:
            continue
        other = kinds.setdefault(s.topic, s)
        if other.kind != s.kind:
            raise LayoutError(
                f"observation.{s.name}.topic {s.topic!r} is read as {s.kind} but observation.{other.name} reads it as "
                f"{other.kind}: one topic carries one type"
            )
    return ObservationTerms(slices, _history(spec.get("history"), "observation"), order, action_dim, param_dim)
