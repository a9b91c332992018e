"""The control path's messages as the bytes DDS delivers: read straight from them, written straight to them, with
no rclpy message objects in between.

Why: rclpy turns each taken message into Python objects field by field, nested message by nested message (an
Odometry is eleven objects, each built twice), and each published one back into C the same way. In the robot
bridge at 50 Hz, taking a tick's three messages so was 30 % of its control loop's CPU (docs/benchmarks.md). Here
a message is read with a few ``struct`` calls into light objects (``SimpleNamespace``) with the attribute paths
its reader uses (``robot.layout``'s field paths, an Observation's and an Action's fields), its arrays numpy views
of the bytes.

What is read: the robot's standard messages (the layout's kinds), the committee's Action (the bridge) and the
sim's Observation (a policy node). What is written: the bridge's Observation and Float64MultiArray command, a
policy node's Action.

The encoding is CDR as ROS 2's rmw implementations publish it on a little-endian machine (XCDR1 "CDR_LE": a 4-byte
encapsulation header, then each primitive aligned to its size from there, an empty sequence's body not aligned,
strings as a uint32 length counting a final NUL). ``read`` returns None for bytes in another encoding (big-endian,
XCDR2), which the caller hands to rclpy instead (``decoded``); bytes too short for their message raise
``SampleError``. The layouts are the message definitions' (sensor_msgs, nav_msgs, geometry_msgs, std_msgs,
pacman_msgs), checked against rclpy's own serialisation in tests/graph/test_cdr.py.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import numpy as np
from rclpy.serialization import deserialize_message

from pacman_ros.robot.layout import IMU, JOINT_STATE, ODOMETRY, TWIST, SampleError

ACTION, OBSERVATION = "action", "observation"  # pacman_msgs/Action and Observation
_CDR_LE = b"\x00\x01"  # the encapsulation id
_ORIGIN = 4  # alignment counts from the end of the encapsulation header


class _Reader:
    """A cursor over one message's bytes."""

    __slots__ = ("buf", "pos")

    def __init__(self, buf: bytes) -> None:
        self.buf, self.pos = buf, _ORIGIN

    def align(self, size: int) -> None:
        self.pos += -(self.pos - _ORIGIN) % size

    def unpack(self, fmt: str, size: int, align: int) -> tuple[Any, ...]:
        self.align(align)
        values = struct.unpack_from("<" + fmt, self.buf, self.pos)
        self.pos += size
        return values

    def u32(self) -> int:
        return int(self.unpack("I", 4, 4)[0])

    def string(self) -> str:
        length = self.u32()
        start = self.pos
        self.pos += length
        if length == 0 or self.pos > len(self.buf):
            raise SampleError(f"a string of {length} bytes at {start} in a message of {len(self.buf)}")
        return self.buf[start : self.pos - 1].decode("utf-8", errors="replace")

    def doubles(self, n: int) -> np.ndarray:
        """``n`` float64 (a fixed array, or a sequence's body), as a read-only view of the bytes; an empty one is
        not aligned (as Fast CDR writes it)."""
        if n:
            self.align(8)
        start = self.pos
        self.pos += 8 * n
        if self.pos > len(self.buf):
            raise SampleError(f"{n} doubles at {start} in a message of {len(self.buf)} bytes")
        return np.frombuffer(self.buf, "<f8", n, start)

    def double_seq(self) -> np.ndarray:
        return self.doubles(self.u32())

    def header(self) -> SimpleNamespace:
        sec, nanosec = self.unpack("iI", 8, 4)
        return SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=nanosec), frame_id=self.string())


def _xyz(v: np.ndarray, i: int) -> SimpleNamespace:
    return SimpleNamespace(x=float(v[i]), y=float(v[i + 1]), z=float(v[i + 2]))


def _xyzw(v: np.ndarray, i: int) -> SimpleNamespace:
    return SimpleNamespace(x=float(v[i]), y=float(v[i + 1]), z=float(v[i + 2]), w=float(v[i + 3]))


def _joint_state(r: _Reader) -> SimpleNamespace:
    header = r.header()
    names = tuple(r.string() for _ in range(r.u32()))
    return SimpleNamespace(
        header=header, name=names, position=r.double_seq(), velocity=r.double_seq(), effort=r.double_seq()
    )


def _imu(r: _Reader) -> SimpleNamespace:
    header = r.header()
    v = r.doubles(37)  # orientation 4, covariance 9, angular_velocity 3, covariance 9, linear_acceleration 3, 9
    return SimpleNamespace(
        header=header,
        orientation=_xyzw(v, 0),
        orientation_covariance=v[4:13],
        angular_velocity=_xyz(v, 13),
        angular_velocity_covariance=v[16:25],
        linear_acceleration=_xyz(v, 25),
        linear_acceleration_covariance=v[28:37],
    )


def _twist_at(v: np.ndarray, i: int) -> SimpleNamespace:
    return SimpleNamespace(linear=_xyz(v, i), angular=_xyz(v, i + 3))


def _odometry(r: _Reader) -> SimpleNamespace:
    header, child = r.header(), r.string()
    v = r.doubles(85)  # pose: position 3, orientation 4, covariance 36; twist: linear 3, angular 3, covariance 36
    pose = SimpleNamespace(position=_xyz(v, 0), orientation=_xyzw(v, 3))
    return SimpleNamespace(
        header=header,
        child_frame_id=child,
        pose=SimpleNamespace(pose=pose, covariance=v[7:43]),
        twist=SimpleNamespace(twist=_twist_at(v, 43), covariance=v[49:85]),
    )


def _twist(r: _Reader) -> SimpleNamespace:
    return _twist_at(r.doubles(6), 0)


def _action(r: _Reader) -> SimpleNamespace:
    header = r.header()
    episode, step, member = r.unpack("IIi", 12, 4)
    return SimpleNamespace(header=header, episode=episode, step=step, member=member, action=r.double_seq())


def _observation(r: _Reader) -> SimpleNamespace:
    header = r.header()
    episode, step = r.unpack("II", 8, 4)
    values = r.double_seq()
    reward, terminated, truncated, success = r.unpack("d???", 11, 8)
    return SimpleNamespace(
        header=header,
        episode=episode,
        step=step,
        observation=values,
        reward=reward,
        terminated=terminated,
        truncated=truncated,
        success=success,
    )


_READERS: dict[str, Callable[[_Reader], SimpleNamespace]] = {
    JOINT_STATE: _joint_state,
    IMU: _imu,
    ODOMETRY: _odometry,
    TWIST: _twist,
    ACTION: _action,
    OBSERVATION: _observation,
}


def read(kind: str, buf: bytes) -> SimpleNamespace | None:
    """One message of ``kind`` from its serialised bytes; None for an encoding other than CDR_LE (let rclpy read
    it); SampleError for bytes that end before the message does."""
    if buf[:2] != _CDR_LE:
        return None
    try:
        return _READERS[kind](_Reader(buf))
    except (struct.error, SampleError) as err:
        raise SampleError(f"a {kind} message of {len(buf)} bytes ends early ({err})") from None


def decoded(kind: str, raw: bytes, msg_type: Any) -> Any:
    """A taken message of ``kind`` from its bytes: read here, or by rclpy as a ``msg_type`` where it is in an
    encoding ``read`` leaves (SampleError if neither can read it)."""
    msg = read(kind, raw)
    if msg is not None:
        return msg
    try:
        return deserialize_message(raw, msg_type)
    except RuntimeError as err:  # rclpy's RMWError: Fast CDR could not read them
        raise SampleError(f"a {kind} message that cannot be read ({type(err).__name__}: {err})") from None


class _Writer:
    """Little-endian XCDR1 bytes, built part by part."""

    __slots__ = ("parts", "size")

    def __init__(self) -> None:
        self.parts: list[bytes] = [_CDR_LE + b"\x00\x00"]
        self.size = 0  # bytes after the encapsulation header

    def put(self, data: bytes) -> None:
        self.parts.append(data)
        self.size += len(data)

    def pad(self, size: int) -> None:
        if gap := -self.size % size:
            self.put(b"\x00" * gap)

    def pack(self, fmt: str, align: int, *values: Any) -> None:
        self.pad(align)
        self.put(struct.pack("<" + fmt, *values))

    def header(self, sec: int, nanosec: int) -> None:
        self.pack("iII", 4, sec, nanosec, 1)  # an empty frame_id: length 1, the NUL
        self.put(b"\x00")

    def double_seq(self, values: np.ndarray) -> None:
        self.pack("I", 4, len(values))
        if len(values):
            self.pad(8)
            self.put(np.ascontiguousarray(values, dtype="<f8").tobytes())

    def bytes(self) -> bytes:
        return b"".join(self.parts)


def observation_bytes(sec: int, nanosec: int, episode: int, step: int, values: np.ndarray) -> bytes:
    """A pacman_msgs/Observation (no reward, not ended) stamped ``sec``/``nanosec``, with an empty frame_id."""
    w = _Writer()
    w.header(sec, nanosec)
    w.pack("II", 4, episode, step)
    w.double_seq(values)
    w.pack("d???", 8, 0.0, False, False, False)  # reward, terminated, truncated, success
    return w.bytes()


def action_bytes(sec: int, nanosec: int, episode: int, step: int, member: int, values: np.ndarray) -> bytes:
    """A pacman_msgs/Action stamped ``sec``/``nanosec``, with an empty frame_id."""
    w = _Writer()
    w.header(sec, nanosec)
    w.pack("IIi", 4, episode, step, member)
    w.double_seq(values)
    return w.bytes()


def float64_array_bytes(values: np.ndarray) -> bytes:
    """A std_msgs/Float64MultiArray of ``values`` with an empty layout (what forward_command_controller reads)."""
    w = _Writer()
    w.pack("II", 4, 0, 0)  # layout: no dimensions, data_offset 0
    w.double_seq(values)
    return w.bytes()
