"""A legged stand-in robot: Gymnasium's Ant-v5 in MuJoCo behind the standard messages a ros2_control robot speaks.

Two nodes in one process, as a ros2_control robot presents itself: ``ant_standin`` (the hardware: sensors out,
``~/reset``) and the controller, ``position_controller`` (or ``effort_controller`` with ``effort_mode``), which
declares the controller's parameters as ros2_control does: ``joints``, and the PD gains ``kp`` and ``kd``.

Out, every tick:
- sensor_msgs/JointState on ``joint_states``: the eight hinges in the MJCF order (hip_1, ankle_1, hip_2, ankle_2,
  hip_3, ankle_3, hip_4, ankle_4), position (rad), velocity (rad/s) and effort: the actuator torque applied at
  the joint in the last physics step (N m, MuJoCo's qfrc_actuator).
- sensor_msgs/Imu on ``imu``, frame ``torso``: orientation (the free joint's quaternion qpos[3:7], MuJoCo's
  w, x, y, z written as ROS's x, y, z, w), angular velocity in the torso frame (the free joint's qvel[3:6]),
  and linear acceleration in the torso frame as an accelerometer measures it: proper acceleration, the
  torso's acceleration minus gravity, so about (0, 0, +9.81) standing still (MuJoCo's
  mj_objectAcceleration after mj_rnePostConstraint, what its accelerometer sensor reads). Instantaneous at
  the published state, no filter. Covariances are zero ("unknown").
- nav_msgs/Odometry on ``odom``, ``odom`` -> ``torso``: pose = the torso's position (pose.position.z is the
  torso's height above the floor) and orientation in the world frame; twist in the child frame (the torso's
  body frame) as REP 105 / nav_msgs say: linear = R^T * the world-frame velocity, angular = qvel[3:6].

In: std_msgs/Float64MultiArray, one value per joint in the controller's ``joints`` order (a permutation of the
eight; default the MJCF order), the last command held:
- ``position_controller/commands``: position targets (rad). A PD loop at the physics rate turns them into
  torques: at each mj_step, tau = kp * (target - q) - kd * qdot, ctrl = tau / gear (150) clipped to the
  actuator's ctrlrange [-1, 1]. Targets are not clipped to the joint limits (the limits are physical: the PD
  pushes against them). Ant-v5's actuators are not in the joints' order (hip_4 and ankle_4 first): each joint
  is mapped to the motor that drives it by name.
- with ``effort_mode``: ``effort_controller/commands``: torques (N m), ctrl = effort / gear, clipped.

Until the first command (and again after ``~/reset``), ``hold_on_start`` holds the initial pose with the PD
(the robot stands); without it the motors are off (the Ant sinks). The initial pose is the one Ant-v5's XML
stores as its custom ``init_qpos`` (torso at 0.55 m, hips 0, ankles at +-1 rad): Gymnasium's own qpos0 puts
the ankles at 0, outside their joint ranges (30 to 70 degrees), which a hold would press against the stops.

Measured (kp 100, kd 15): holding, the torso stands at 0.562 m; with zero torque the Ant sinks slowly (0.553 m
after 3 s of robot time, 0.46 m after 12 s) and settles on the ankles' joint stops (0.52 rad) at 0.372 m after
about 16 s; feet friction and the joints' damping make the fall a slow creep, not a drop. The gains: the
joints' inertia is dominated by the model's armature (1 kg m^2), so kp 100 gives about 10 rad/s, and kd 15
(plus the joint's damping 1) about 0.8 of critical damping: a step of 0.3 rad settles within 0.05 rad in
0.3 s without overshoot, and the loaded ankles sag 0.013 rad. The Ant weighs 0.91 kg: no torque near the
motors' 150 N m is needed.

Physics: each tick steps Ant-v5's frame_skip (5) mj_steps of 0.01 s (RK4) with the PD at each, so a tick is
0.05 s of robot time; ticks come at ``rate_hz`` of wall-clock time (20: real time; more runs it faster than
real time, which a test may use to see a slow fall sooner). Robot time is the number of ticks times 0.05 s.

    python -m tests.robot.ant_standin --ros-args -p kp:=100.0 -p kd:=15.0
    python -m tests.robot.ant_standin --ros-args -r __ns:=/ant -p effort_mode:=true

A namespace (``-r __ns:=``) applies to both nodes; do not rename with ``__node`` (it would name both alike).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from pacman_ros.nodes.parameters import accept, declare, refuse
from pacman_ros.nodes.qos import EVENTS
from pacman_ros.nodes.runner import ConfigurationError, run_node, spin_until_shutdown
from pacman_ros.nodes.wire import stamp_now

KP, KD = 100.0, 15.0  # see the module docstring: about 0.8 of critical damping on the armature's 1 kg m^2


def ant_model() -> tuple[gym.Env, mujoco.MjModel, mujoco.MjData]:
    env = gym.make("Ant-v5")
    return env, env.unwrapped.model, env.unwrapped.data  # type: ignore[attr-defined]


def hinge_names(model: mujoco.MjModel) -> list[str]:
    """The hinge joints in the MJCF order (the free joint, ``root``, left out)."""
    return [
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        for j in range(model.njnt)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
    ]


def gains(value: Any, name: str, joints: list[str]) -> np.ndarray:
    """A gain given as one number (every joint) or one per joint in ``joints`` order; ValueError if not."""
    try:
        single = isinstance(value, int | float) and not isinstance(value, bool)
        values = np.full(len(joints), float(value)) if single else np.array(value, dtype=float)
    except (TypeError, ValueError):
        values = np.array([])
    if values.shape != (len(joints),) or not np.all(np.isfinite(values)) or np.any(values < 0):
        raise ValueError(f"{name}: expected one number >= 0 or {len(joints)} (one per joint), got {value!r}")
    return values


class AntStandin(Node):
    """Ant-v5 stepped at a fixed rate by a timer; a PD (or the efforts) on its motors at each physics step."""

    def __init__(self) -> None:
        super().__init__("ant_standin")
        self.env, self.model, self.data = ant_model()
        m = self.model
        self.names = hinge_names(m)
        init = np.array(m.numeric("init_qpos").data, dtype=float)
        rate = declare(self, "rate_hz", 20.0, "Ticks (0.05 s of robot time each) per second of wall-clock time.",
                       float_range=(0.1, 1000.0))  # fmt: skip
        self.hold_on_start = declare(
            self, "hold_on_start", True, "Hold the initial pose with the PD until the first command (and after "
            "~/reset); false: motors off until then.", read_only=True)  # fmt: skip
        self.effort_mode = declare(
            self, "effort_mode", False, "Take torques (N m) on effort_controller/commands instead of position "
            "targets on position_controller/commands.", read_only=True)  # fmt: skip
        pose = declare(
            self, "initial_pose", init[7:].tolist(), "The joints' initial pose (rad, MJCF order), held until the "
            "first command; default Ant-v5's init_qpos (hips 0, ankles +-1).", read_only=True)  # fmt: skip
        if len(pose) != len(self.names):
            raise ConfigurationError(f"initial_pose: expected {len(self.names)} values (MJCF order), got {len(pose)}")
        self.initial_qpos = init.copy()
        self.initial_qpos[7:] = pose
        joint_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in self.names]
        self.qadr = np.array([m.jnt_qposadr[j] for j in joint_ids])
        self.dadr = np.array([m.jnt_dofadr[j] for j in joint_ids])
        # Ant-v5's motors are not in the joints' order: the motor driving each joint (MJCF joint order).
        self.motor = np.array([int(np.flatnonzero(m.actuator_trnid[:, 0] == j)[0]) for j in joint_ids])
        self.gear = m.actuator_gear[self.motor, 0].copy()
        self.ctrl_low, self.ctrl_high = m.actuator_ctrlrange[self.motor].T.copy()
        self.torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
        self.frame_skip = int(self.env.unwrapped.frame_skip)  # type: ignore[attr-defined]

        self.controller = Controller("effort_controller" if self.effort_mode else "position_controller", self)
        self.targets: np.ndarray | None = None  # position targets, MJCF order; None: motors off
        self.efforts: np.ndarray | None = None  # effort_mode: the last efforts, MJCF order
        self.reset_state()

        self.joint_pub = self.create_publisher(JointState, "joint_states", EVENTS)
        self.imu_pub = self.create_publisher(Imu, "imu", EVENTS)
        self.odom_pub = self.create_publisher(Odometry, "odom", EVENTS)
        self.create_subscription(Float64MultiArray, f"{self.controller.get_name()}/commands", self.on_command, EVENTS)
        self.create_service(Trigger, "~/reset", self.on_reset)
        self.create_timer(1.0 / rate, self.tick)
        self.spinner = SingleThreadedExecutor(context=self.context)
        self.spinner.add_node(self)
        self.spinner.add_node(self.controller)
        mode = "efforts on" if self.effort_mode else "position targets on"
        self.get_logger().info(
            f"Ant-v5 at {rate:g} Hz, {mode} {self.controller.get_name()}/commands in the order "
            f"{', '.join(self.controller.joints)}; kp {self.controller.kp.tolist()}, kd {self.controller.kd.tolist()}"
        )

    def reset_state(self) -> None:
        """The initial pose, at rest; the hold (or motors off) until the next command."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.initial_qpos
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)
        self.targets = self.initial_qpos[7:].copy() if self.hold_on_start else None
        self.efforts = None

    def on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.reset_state()
        response.success = True
        response.message = "the Ant is back at its initial pose" + (", holding it" if self.hold_on_start else "")
        return response

    def on_command(self, msg: Float64MultiArray) -> None:
        values = np.array(msg.data, dtype=np.float64)
        order = self.controller.order
        if values.shape != order.shape or not np.all(np.isfinite(values)):
            self.get_logger().error(f"ignored command {values.tolist()}: expected {order.size} finite values")
            return
        mjcf = np.empty(order.size)
        mjcf[order] = values
        if self.effort_mode:
            self.efforts = mjcf
        else:
            self.targets = mjcf

    def torques(self) -> np.ndarray:
        """The torque on each joint now (MJCF order): the efforts, or the PD on the targets, or none."""
        if self.efforts is not None:
            return self.efforts
        if self.targets is None:
            return np.zeros(len(self.names))
        q, qdot = self.data.qpos[self.qadr], self.data.qvel[self.dadr]
        return self.controller.kp_mjcf * (self.targets - q) - self.controller.kd_mjcf * qdot

    def tick(self) -> None:
        for _ in range(self.frame_skip):
            self.data.ctrl[self.motor] = np.clip(self.torques() / self.gear, self.ctrl_low, self.ctrl_high)
            mujoco.mj_step(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)  # the derived quantities (and accelerations) of the new state
        mujoco.mj_rnePostConstraint(self.model, self.data)
        joints, imu, odom = self.messages()
        for msg in (joints, imu, odom):
            stamp_now(msg.header.stamp)
        # joint_states last, as a driver whose joint state closes its cycle: a bridge ticking on it (tick_on) then
        # finds the same cycle's Imu and Odometry already sent.
        self.imu_pub.publish(imu)
        self.odom_pub.publish(odom)
        self.joint_pub.publish(joints)

    def messages(self) -> tuple[JointState, Imu, Odometry]:
        d = self.data
        joints = JointState(
            name=self.names,
            position=d.qpos[self.qadr].tolist(),
            velocity=d.qvel[self.dadr].tolist(),
            effort=d.qfrc_actuator[self.dadr].tolist(),
        )
        w, x, y, z = (float(v) for v in d.qpos[3:7])
        rotation = d.xmat[self.torso].reshape(3, 3)  # body -> world
        accel = np.zeros(6)  # angular, linear; in the torso frame, gravity included as an accelerometer reads it
        mujoco.mj_objectAcceleration(self.model, d, mujoco.mjtObj.mjOBJ_BODY, self.torso, accel, 1)
        omega = d.qvel[3:6]  # a free joint's angular velocity is in the body frame
        imu = Imu()
        imu.header.frame_id = "torso"
        imu.orientation.x, imu.orientation.y, imu.orientation.z, imu.orientation.w = x, y, z, w
        imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = (float(v) for v in omega)
        imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z = (float(v) for v in accel[3:])
        odom = Odometry()
        odom.header.frame_id, odom.child_frame_id = "odom", "torso"
        p = odom.pose.pose
        p.position.x, p.position.y, p.position.z = (float(v) for v in d.qpos[0:3])
        p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = x, y, z, w
        t = odom.twist.twist
        t.linear.x, t.linear.y, t.linear.z = (float(v) for v in rotation.T @ d.qvel[0:3])
        t.angular.x, t.angular.y, t.angular.z = (float(v) for v in omega)
        return joints, imu, odom

    def run(self) -> bool:
        spin_until_shutdown(self.spinner)
        return True

    def close(self) -> None:
        self.spinner.shutdown(timeout_sec=2.0)
        self.controller.destroy_node()
        self.env.close()


class Controller(Node):
    """The controller's parameters, as ros2_control declares them: ``joints`` (read-only) and the gains."""

    def __init__(self, name: str, robot: AntStandin) -> None:
        super().__init__(name, namespace=robot.get_namespace(), context=robot.context)
        self.robot_joints = robot.names
        self.joints: list[str] = list(declare(
            self, "joints", list(robot.names), "The joints of the commands, in their order (a permutation of the "
            f"robot's: {', '.join(robot.names)}).", read_only=True))  # fmt: skip
        if sorted(self.joints) != sorted(robot.names):
            raise ConfigurationError(
                f"{name}.joints: expected each of {', '.join(robot.names)} once, got {', '.join(self.joints)}"
            )
        self.order = np.array([robot.names.index(n) for n in self.joints])  # command index -> MJCF index
        self.kp = self.kd = self.kp_mjcf = self.kd_mjcf = np.zeros(self.order.size)
        what = "the hold until the first effort command" if robot.effort_mode else "the position loop"
        for gain, default, unit in (("kp", KP, "N m/rad"), ("kd", KD, "N m s/rad")):
            descriptor = ParameterDescriptor(
                name=gain,
                description=f"PD gain of {what} ({unit}): one number for every joint, or one per joint in "
                "the joints order. Settable at run time.",
                dynamic_typing=True,
            )
            value = self.declare_parameter(gain, default, descriptor).value
            try:
                self.set_gain(gain, gains(value, gain, self.joints))
            except ValueError as err:
                raise ConfigurationError(f"{name}.{err}") from err
        self.add_on_set_parameters_callback(self.on_set)

    def set_gain(self, gain: str, values: np.ndarray) -> None:
        """A gain in the joints order, kept also in the MJCF order the PD loop uses."""
        mjcf = np.empty(self.order.size)
        mjcf[self.order] = values
        setattr(self, gain, values)
        setattr(self, f"{gain}_mjcf", mjcf)

    def on_set(self, params: list[Parameter]) -> SetParametersResult:
        changed = {}
        for p in params:
            if p.name in ("kp", "kd"):
                try:
                    changed[p.name] = gains(p.value, p.name, self.joints)
                except ValueError as err:
                    return refuse(str(err))
        for gain, values in changed.items():
            self.set_gain(gain, values)
        return accept()


def main(argv: list[str] | None = None) -> int:
    return run_node(AntStandin, argv, "ant-standin", "A stand-in Ant-v5 quadruped on standard ROS messages.")


if __name__ == "__main__":
    raise SystemExit(main())
