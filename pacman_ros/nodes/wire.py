"""Numbers on the wire: float64[] message fields to numpy and back without per-element Python work.

rclpy keeps float64[] fields as array.array('d'); building one from bytes is a memcpy, while
building it from a numpy array or a list walks every element.
"""

from __future__ import annotations

import array
import time

import numpy as np
from builtin_interfaces.msg import Time


def to_wire(values: np.ndarray) -> array.array:
    """A float64 vector as the array.array a float64[] field stores."""
    return array.array("d", np.ascontiguousarray(values, dtype=np.float64).tobytes())


def from_wire(field: array.array) -> np.ndarray:
    """A float64[] field as a read-only numpy vector sharing its memory."""
    return np.frombuffer(field, dtype=np.float64)


def stamp_now(stamp: Time) -> None:
    """Set a header stamp to the system clock (what a node's ROS clock reads without use_sim_time), cheaply."""
    stamp.sec, stamp.nanosec = wall_stamp()


def wall_stamp() -> tuple[int, int]:
    """The system clock as a stamp's seconds and nanoseconds."""
    return divmod(time.time_ns(), 1_000_000_000)


def stamp_seconds(stamp: Time) -> float:
    """A header stamp as seconds since the epoch."""
    return stamp.sec + stamp.nanosec * 1e-9
