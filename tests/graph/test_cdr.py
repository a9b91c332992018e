"""nodes/cdr.py against rclpy's own serialisation: every kind of message the bridge and a policy node take,
read from the bytes rclpy writes, gives the values the message holds (joint names of every length, so every
alignment; empty arrays anywhere); what they write, rclpy reads back as written; bytes in another encoding go to
rclpy, and bytes that end early are refused naming the kind."""

from __future__ import annotations

import array

import numpy as np
import pytest
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray

from pacman_msgs.msg import Action, Observation
from pacman_ros.nodes import cdr
from pacman_ros.robot.layout import FIELDS, IMU, JOINT_STATE, ODOMETRY, TWIST, SampleError, field_reader

RNG = np.random.default_rng(7)


def fill(msg: object, paths: tuple[str, ...]) -> None:
    """Random values in every scalar field the layout may name (the derived angles are computed, not set)."""
    for path in paths:
        *parents, last = path.split(".")
        if last in ("roll", "pitch", "yaw") or last.startswith("angle_"):
            continue
        owner = msg
        for name in parents:
            owner = getattr(owner, name)
        setattr(owner, last, float(RNG.normal()))


def stamped(msg: object, frame: str) -> object:
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1_798_000_000, 123_456_789  # type: ignore[attr-defined]
    msg.header.frame_id = frame  # type: ignore[attr-defined]
    return msg


def same_fields(kind: str, msg: object) -> None:
    read = cdr.read(kind, serialize_message(msg))
    assert read is not None
    for path in FIELDS[kind]:
        assert field_reader(path)(read) == pytest.approx(field_reader(path)(msg), abs=1e-12), path


@pytest.mark.parametrize("frame", ["", "o", "odom", "odom_frame"])
def test_odometry_and_imu_fields_covariances_and_headers(frame: str) -> None:
    odom = stamped(Odometry(child_frame_id=frame + "_child"), frame)
    fill(odom, FIELDS[ODOMETRY])
    odom.pose.covariance, odom.twist.covariance = RNG.normal(size=36), RNG.normal(size=36)
    same_fields(ODOMETRY, odom)
    read = cdr.read(ODOMETRY, serialize_message(odom))
    assert read is not None
    assert (read.header.stamp.sec, read.header.stamp.nanosec, read.header.frame_id) == (
        1_798_000_000,
        123_456_789,
        frame,
    )
    assert read.child_frame_id == frame + "_child"
    np.testing.assert_array_equal(read.pose.covariance, odom.pose.covariance)
    np.testing.assert_array_equal(read.twist.covariance, odom.twist.covariance)

    imu = stamped(Imu(), frame)
    fill(imu, FIELDS[IMU])
    imu.linear_acceleration_covariance = RNG.normal(size=9)
    same_fields(IMU, imu)
    read = cdr.read(IMU, serialize_message(imu))
    assert read is not None
    np.testing.assert_array_equal(read.linear_acceleration_covariance, imu.linear_acceleration_covariance)

    twist = Twist()
    fill(twist, FIELDS[TWIST])
    same_fields(TWIST, twist)


@pytest.mark.parametrize("name_length", range(1, 9))
@pytest.mark.parametrize("empty", [(), ("position",), ("velocity",), ("effort",), ("position", "velocity", "effort")])
def test_joint_states_at_every_alignment_with_empty_arrays_anywhere(name_length: int, empty: tuple[str, ...]) -> None:
    names = ["j" * name_length + str(i) for i in range(3)]
    msg = stamped(JointState(name=names), "x" * name_length)
    for column in ("position", "velocity", "effort"):
        setattr(msg, column, [] if column in empty else RNG.normal(size=3).tolist())
    read = cdr.read(JOINT_STATE, serialize_message(msg))
    assert read is not None
    assert read.name == tuple(names) and read.header.frame_id == "x" * name_length
    for column in ("position", "velocity", "effort"):
        np.testing.assert_array_equal(read.__dict__[column], np.asarray(getattr(msg, column)), err_msg=column)


@pytest.mark.parametrize("values", [[], [0.25, -1.5, 3.0]])
def test_actions_and_observations_both_ways(values: list[float]) -> None:
    msg = stamped(Action(episode=4, step=1_000_001, member=-1, action=array.array("d", values)), "m")
    read = cdr.read(cdr.ACTION, serialize_message(msg))
    assert read is not None
    assert (read.episode, read.step, read.member, read.header.frame_id) == (4, 1_000_001, -1, "m")
    np.testing.assert_array_equal(read.action, values)
    back = deserialize_message(cdr.action_bytes(12, 345, 4, 1_000_001, 2, np.array(values)), Action)
    assert (back.header.stamp.sec, back.header.stamp.nanosec, back.episode, back.step, back.member) == (
        12,
        345,
        4,
        1_000_001,
        2,
    )
    np.testing.assert_array_equal(back.action, values)

    obs = stamped(Observation(episode=3, step=7, observation=array.array("d", values), reward=-0.5), "s")
    obs.terminated, obs.truncated, obs.success = True, False, True
    read = cdr.read(cdr.OBSERVATION, serialize_message(obs))
    assert read is not None
    assert (read.episode, read.step, read.reward, read.terminated, read.truncated, read.success) == (
        3, 7, -0.5, True, False, True,
    )  # fmt: skip
    np.testing.assert_array_equal(read.observation, values)


def test_decoded_reads_what_cdr_leaves_with_rclpy_and_refuses_garbage() -> None:
    raw = serialize_message(Action(episode=1, step=2, member=3, action=array.array("d", [1.0])))
    assert cdr.decoded(cdr.ACTION, raw, Action).member == 3
    with pytest.raises(SampleError, match="action"):
        cdr.decoded(cdr.ACTION, b"\x00\x07\x00\x00\x01", Action)


@pytest.mark.parametrize("size", [0, 1, 17])
def test_what_the_bridge_writes_rclpy_reads_back(size: int) -> None:
    values = RNG.normal(size=size)
    obs = deserialize_message(cdr.observation_bytes(12, 345, 0, 99, values), Observation)
    assert (obs.header.stamp.sec, obs.header.stamp.nanosec, obs.header.frame_id) == (12, 345, "")
    assert (obs.episode, obs.step, obs.reward, obs.terminated, obs.truncated, obs.success) == (
        0,
        99,
        0.0,
        False,
        False,
        False,
    )
    np.testing.assert_array_equal(obs.observation, values)
    command = deserialize_message(cdr.float64_array_bytes(values), Float64MultiArray)
    assert list(command.layout.dim) == [] and command.layout.data_offset == 0
    np.testing.assert_array_equal(command.data, values)


def test_another_encoding_is_left_to_rclpy_and_short_bytes_are_refused() -> None:
    raw = serialize_message(JointState(name=["a"], position=[1.0]))
    assert cdr.read(JOINT_STATE, b"\x00\x07" + raw[2:]) is None  # XCDR2 little-endian
    assert cdr.read(JOINT_STATE, b"\x00\x00" + raw[2:]) is None  # big-endian
    for cut in (6, 20, len(raw) - 9):
        with pytest.raises(SampleError, match="joint_state"):
            cdr.read(JOINT_STATE, raw[:cut])
