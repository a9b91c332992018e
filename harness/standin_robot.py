"""A stand-in robot: MuJoCo HalfCheetah behind the standard messages a ros2_control robot speaks, nothing else.

Out, every control step: sensor_msgs/JointState on ``joint_states`` (the six actuated joints of the MJCF
model, by their MJCF names: position, velocity) and nav_msgs/Odometry on ``odom`` (the planar root: x and z,
the rooty angle as a quaternion about y, and the root's velocities; as MuJoCo's slide and hinge joints measure
them, in the odom frame). In: std_msgs/Float64MultiArray on ``effort_controller/commands``, one value per
actuator in the MJCF order, as a forward_command_controller takes it; the last command is held (zeros before
the first). The model steps at a fixed real-time rate (``rate_hz``, 20: HalfCheetah's 0.05 s control step).

The ``fault`` parameter (settable at run time) lets a test break a sensor: ``silent`` stops the JointState,
``nan`` sends one NaN joint position; ``none`` is a healthy robot.

    python -m harness.standin_robot --ros-args -p rate_hz:=20.0
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from gymnasium.envs.mujoco.half_cheetah_v5 import HalfCheetahEnv
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from pacman_ros.nodes.parameters import declare
from pacman_ros.nodes.qos import EVENTS
from pacman_ros.nodes.runner import run_node, spin_until_shutdown
from pacman_ros.nodes.wire import stamp_now

FAULTS = ("none", "silent", "nan")
ROOT_JOINTS = 3  # rootx, rootz, rooty: the planar body; the rest are the actuated joints


def joint_names(env: HalfCheetahEnv) -> list[str]:
    model = env.unwrapped.model
    return [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(ROOT_JOINTS, model.njnt)]


def robot_messages(env: HalfCheetahEnv, names: list[str]) -> tuple[JointState, Odometry]:
    """The robot's state as a joint_state_broadcaster and an odometry source would publish it."""
    qpos, qvel = env.unwrapped.data.qpos, env.unwrapped.data.qvel
    joints = JointState(name=names, position=qpos[ROOT_JOINTS:].tolist(), velocity=qvel[ROOT_JOINTS:].tolist())
    odom = Odometry()
    odom.header.frame_id, odom.child_frame_id = "odom", "torso"
    odom.pose.pose.position.x, odom.pose.pose.position.z = float(qpos[0]), float(qpos[1])
    # rooty as a rotation about y, its sign kept (no w >= 0 flip): the angle reads back exactly within +-2 pi.
    odom.pose.pose.orientation.w = math.cos(qpos[2] / 2.0)
    odom.pose.pose.orientation.y = math.sin(qpos[2] / 2.0)
    odom.twist.twist.linear.x, odom.twist.twist.linear.z = float(qvel[0]), float(qvel[1])
    odom.twist.twist.angular.y = float(qvel[2])
    return joints, odom


class StandinRobot(Node):
    """HalfCheetah stepped at a fixed rate by a timer, with the last command held."""

    def __init__(self) -> None:
        super().__init__("standin_robot")
        rate = declare(self, "rate_hz", 20.0, "Model steps per second of wall-clock time.", float_range=(0.1, 1000.0))
        declare(self, "fault", "none", f"A broken sensor for a test: one of {', '.join(FAULTS)}.")
        self.env = HalfCheetahEnv()
        self.env.reset(seed=0)
        self.names = joint_names(self.env)
        self.command = np.zeros(self.env.action_space.shape)
        self.joint_pub = self.create_publisher(JointState, "joint_states", EVENTS)
        self.odom_pub = self.create_publisher(Odometry, "odom", EVENTS)
        self.create_subscription(Float64MultiArray, "effort_controller/commands", self.on_command, EVENTS)
        self.create_timer(1.0 / rate, self.step)
        self.spinner = SingleThreadedExecutor(context=self.context)
        self.spinner.add_node(self)
        self.get_logger().info(f"HalfCheetah at {rate:g} Hz: joints {', '.join(self.names)}")

    def on_command(self, msg: Float64MultiArray) -> None:
        command = np.array(msg.data, dtype=np.float64)
        if command.shape == self.command.shape and np.all(np.isfinite(command)):
            self.command = command
        else:
            self.get_logger().error(f"ignored command {command.tolist()}: expected {self.command.size} finite values")

    def step(self) -> None:
        self.env.step(np.clip(self.command, -1.0, 1.0))
        joints, odom = robot_messages(self.env, self.names)
        fault = self.get_parameter("fault").value
        if fault == "nan":
            joints.position[0] = math.nan
        for msg in (joints, odom):
            stamp_now(msg.header.stamp)
        if fault != "silent":
            self.joint_pub.publish(joints)
        self.odom_pub.publish(odom)

    def run(self) -> bool:
        spin_until_shutdown(self.spinner)
        return True

    def close(self) -> None:
        self.spinner.shutdown(timeout_sec=2.0)
        self.env.close()


def main(argv: list[str] | None = None) -> int:
    return run_node(StandinRobot, argv, "standin-robot", "A stand-in HalfCheetah robot on standard ROS messages.")


if __name__ == "__main__":
    raise SystemExit(main())
