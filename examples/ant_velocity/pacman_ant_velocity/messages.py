"""The Ant's standard messages from its MuJoCo state, as message-like objects (no ROS): what the robot publishes.

``AntMessages.read(data)`` gives three ``types.SimpleNamespace`` objects with the fields of sensor_msgs/JointState
(name, position, velocity, effort), sensor_msgs/Imu (orientation x, y, z, w; angular_velocity; linear_acceleration)
and nav_msgs/Odometry (pose.pose, twist.twist), made from the state exactly as the Ant stand-in robot makes its
messages (tests/robot/ant_standin.py, ``AntStandin.messages``). That conversion lives in a node module that
imports rclpy and the message packages, so it is written out again here, value for value; the plugin's tests
feed both the same MuJoCo states and require the same observation (tests/robot/test_ant_family.py):

- JointState: the eight hinges in the MJCF order (hip_1, ankle_1, ..., ankle_4), position, velocity, and effort =
  qfrc_actuator at the joint;
- Imu: orientation = the free joint's quaternion qpos[3:7] (MuJoCo's w, x, y, z as ROS's x, y, z, w), angular
  velocity = qvel[3:6] (body frame), linear acceleration = mj_objectAcceleration of the torso in its own frame
  (what an accelerometer reads: about (0, 0, +9.81) standing still; needs mj_rnePostConstraint first);
- Odometry: pose = the torso's position qpos[0:3] and orientation; twist in the torso frame: linear = R^T qvel[0:3]
  (R = xmat of the torso, body -> world), angular = qvel[3:6].

The derived quantities (xmat, the acceleration) must be those of the current state: call ``mj_forward`` and
``mj_rnePostConstraint`` after stepping, as the stand-in does each tick.
"""

from __future__ import annotations

from types import SimpleNamespace

import mujoco
import numpy as np


def hinge_names(model: mujoco.MjModel) -> list[str]:
    """The hinge joints in the MJCF order (the free joint, ``root``, left out), as the stand-in lists them."""
    return [
        str(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j))
        for j in range(model.njnt)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
    ]


def _xyz(x: float, y: float, z: float) -> SimpleNamespace:
    return SimpleNamespace(x=x, y=y, z=z)


class AntMessages:
    """The addresses of the Ant's joints and torso in one model, and its messages at a state of that model."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.names = hinge_names(model)
        joint_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in self.names]
        self.qadr = np.array([model.jnt_qposadr[j] for j in joint_ids])
        self.dadr = np.array([model.jnt_dofadr[j] for j in joint_ids])
        self.torso = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")

    def read(self, data: mujoco.MjData) -> tuple[SimpleNamespace, SimpleNamespace, SimpleNamespace]:
        """(JointState, Imu, Odometry) at the data's current state."""
        d = data
        joints = SimpleNamespace(
            name=list(self.names),
            position=d.qpos[self.qadr].tolist(),
            velocity=d.qvel[self.dadr].tolist(),
            effort=d.qfrc_actuator[self.dadr].tolist(),
        )
        w, x, y, z = (float(v) for v in d.qpos[3:7])
        rotation = d.xmat[self.torso].reshape(3, 3)  # body -> world
        accel = np.zeros(6)  # angular, linear; in the torso frame, gravity included as an accelerometer reads it
        mujoco.mj_objectAcceleration(self.model, d, mujoco.mjtObj.mjOBJ_BODY, self.torso, accel, 1)
        omega = d.qvel[3:6]  # a free joint's angular velocity is in the body frame
        imu = SimpleNamespace(
            orientation=SimpleNamespace(x=x, y=y, z=z, w=w),
            angular_velocity=_xyz(*(float(v) for v in omega)),
            linear_acceleration=_xyz(*(float(v) for v in accel[3:])),
        )
        linear = rotation.T @ d.qvel[0:3]
        odom = SimpleNamespace(
            pose=SimpleNamespace(
                pose=SimpleNamespace(
                    position=_xyz(*(float(v) for v in d.qpos[0:3])),
                    orientation=SimpleNamespace(x=x, y=y, z=z, w=w),
                )
            ),
            twist=SimpleNamespace(
                twist=SimpleNamespace(
                    linear=_xyz(*(float(v) for v in linear)), angular=_xyz(*(float(v) for v in omega))
                )
            ),
        )
        return joints, imu, odom
