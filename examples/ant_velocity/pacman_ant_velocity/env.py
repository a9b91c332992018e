"""The AntVelocity environment: Gymnasium's MuJoCo Ant-v5 on position targets, observed as the robot bridge observes.

What the members train on is what runs on the robot (the Ant stand-in, tests/robot/ant_standin.py, behind the
robot bridge), piece by piece:

- **The observation** is built from the ``pacman_robot_bridge`` section of the family's robot params file
  (``ant_robot.yaml``) by ``pacman_ros.robot.config.parse_robot`` and ``terms.ObservationBuilder``, the bridge's
  own parser and builder, fed the robot's standard messages made from the MuJoCo state (``messages.py``,
  message-like objects with the stand-in's values). The history (3 whole frames, oldest first) fills with the
  first frame at every reset; the last action is the policy's, zero at reset.
- **The action** is in the policy's joint order (all hips, then all ankles), in [-1, 1]^8. The file's command
  mapping turns it into position targets, ``clip(default_pose + scale * action, lower, upper)``, in the
  controller's (MJCF) order, as the bridge does before it publishes them.
- **The controller** is the stand-in's: at every physics substep (5 of 0.01 s per step, so 0.05 s a step)
  ``tau = kp (target - q) - kd qdot`` with kp 100, kd 15, ``ctrl = clip(tau / gear, ctrlrange)`` on the motor
  that drives each joint, found by name (Ant-v5's motors are not in the joints' order). After the substeps
  ``mj_forward`` and ``mj_rnePostConstraint``, as the stand-in's tick, so the messages read the new state.
- **The start** is ant.xml's ``init_qpos`` (torso at 0.55 m, hips 0, ankles +-1 rad), the stand-in's initial
  pose, with Ant-v5's reset noise (uniform +-0.1 rad) on the hinges only and its noise (0.1 N(0, 1)) on the
  velocities; the torso's position and orientation are not perturbed.

reward = -|v_x - target| - 0.05 |a|^2 + 1 while healthy (v_x: the torso's world x displacement over the step / dt);
the episode terminates when the torso leaves Ant-v5's healthy height (0.2 .. 1.0 m) or the state is not finite,
and is truncated at 200 steps. A new target applies from the next step (no reset): the observation's command
and the reward both change at once.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, cast

import mujoco
import numpy as np
import yaml
from gymnasium.envs.mujoco.ant_v5 import AntEnv
from gymnasium.spaces import Box

from pacman_ant_velocity.family import AntVelocityFamily
from pacman_ant_velocity.messages import AntMessages
from pacman_ros.robot.config import RobotConfig, parse_robot
from pacman_ros.robot.layout import IMU, JOINT_STATE, ODOMETRY, SampleError
from pacman_ros.robot.terms import ObservationBuilder
from pacman_ros.sim.env import TASK_VELOCITY, TaskEnv
from pacman_ros.tasks.family import Task

BRIDGE_SECTION = "pacman_robot_bridge"
KP, KD = 100.0, 15.0  # the stand-in's default PD gains (N m/rad, N m s/rad), every joint
RESET_NOISE = 0.1  # Ant-v5's reset_noise_scale


def robot_section(path: str | Path) -> dict[str, Any]:
    """The robot bridge's parameters from a ROS 2 parameter file (``pacman_robot_bridge: ros__parameters: ...``)."""
    doc = yaml.safe_load(Path(path).read_text())
    try:
        return cast(dict[str, Any], doc[BRIDGE_SECTION]["ros__parameters"])
    except (KeyError, TypeError):
        raise ValueError(f"{path}: no {BRIDGE_SECTION}: ros__parameters: section") from None


def robot_config(family: AntVelocityFamily, path: str | Path | None = None) -> RobotConfig:
    """The observation, command and safe behaviour of the family's robot params file, checked against its sizes."""
    section = robot_section(family.robot_params if path is None else path)
    return parse_robot(
        section, obs_dim=family.obs_dim, action_dim=family.action_dim, param_dim=family.param_dim, whose="the family's"
    )


class PositionAnt(AntEnv):
    """Ant-v5 whose action is the policy's position offsets and whose observation is the robot file's."""

    def __init__(self, robot: RobotConfig, reset_noise_scale: float = RESET_NOISE) -> None:
        super().__init__(reset_noise_scale=reset_noise_scale, include_cfrc_ext_in_observation=False)
        m = self.model
        self.robot = robot
        self.ant = AntMessages(m)
        self.names = self.ant.names  # MJCF order: hip_1, ankle_1, ..., hip_4, ankle_4
        self.init_qpos = np.array(m.numeric("init_qpos").data, dtype=np.float64)  # ant.xml's, not qpos0
        self.default_targets = self.init_qpos[7:].copy()
        joint_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in self.names]
        self.qadr, self.dadr = self.ant.qadr, self.ant.dadr
        # The motor driving each joint (MJCF joint order), by the actuator's transmission: as the stand-in.
        self.motor = np.array([int(np.flatnonzero(m.actuator_trnid[:, 0] == j)[0]) for j in joint_ids])
        self.gear = m.actuator_gear[self.motor, 0].copy()
        self.ctrl_low, self.ctrl_high = m.actuator_ctrlrange[self.motor].T.copy()
        self.kp_mjcf = np.full(len(self.names), KP)
        self.kd_mjcf = np.full(len(self.names), KD)
        missing = [j for j in robot.command.joints if j not in self.names]
        if missing:
            raise ValueError(f"command.joints names joints the Ant has not: {', '.join(missing)} ({self.names})")
        # command.joints (the controller's order) -> MJCF index: the stand-in's controller ``order``.
        self.command_index = np.array([self.names.index(j) for j in robot.command.joints])
        kinds = {IMU: 1, ODOMETRY: 2, JOINT_STATE: 0}
        unknown = {t: k for t, k in robot.observation.topics.items() if k not in kinds}
        if unknown:
            raise ValueError(f"the Ant publishes JointState, Imu and Odometry; the observation reads {unknown}")
        self.topic_message = {topic: kinds[kind] for topic, kind in robot.observation.topics.items()}
        self.builder = ObservationBuilder(robot.observation)
        self.command = np.zeros(robot.observation.param_dim)  # the task parameters the observation holds
        self.targets = self.default_targets.copy()  # the position targets being held, MJCF order
        size = robot.observation.size
        self.observation_space = Box(low=-np.inf, high=np.inf, shape=(size,), dtype=np.float64)
        self.action_space = Box(low=-1.0, high=1.0, shape=(len(self.names),), dtype=np.float32)

    # -- the robot's side -------------------------------------------------------------------------
    def messages(self) -> dict[str, Any]:
        """The newest message of every topic the observation reads (JointState, Imu, Odometry objects)."""
        msgs = self.ant.read(self.data)
        return {topic: msgs[i] for topic, i in self.topic_message.items()}

    def targets_for(self, action: np.ndarray) -> np.ndarray:
        """The position targets (MJCF order) of one policy action: the file's command mapping, as the bridge."""
        targets = np.full(len(self.names), np.nan)
        if np.all(np.isfinite(action)):
            targets[self.command_index] = self.robot.command.target(action)
        return targets

    def torques(self) -> np.ndarray:
        """The PD's torque on each joint now (MJCF order), as the stand-in's position controller."""
        q, qdot = self.data.qpos[self.qadr], self.data.qvel[self.dadr]
        return self.kp_mjcf * (self.targets - q) - self.kd_mjcf * qdot

    def _observe(self, action: np.ndarray) -> np.ndarray:
        if not np.all(np.isfinite(action)):
            return np.full(self.robot.observation.size, np.nan)  # TaskEnv reports the fault
        self.builder.record_action(action)
        try:
            return self.builder.build(self.messages(), task=self.command)
        except SampleError:
            return np.full(self.robot.observation.size, np.nan)

    # -- Gymnasium -------------------------------------------------------------------------------
    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = np.asarray(action, dtype=np.float64).reshape(-1)
        if action.shape != (len(self.names),):
            raise ValueError(f"expected {len(self.names)} action values (policy order); got shape {action.shape}")
        self.targets = self.targets_for(action)
        x_before, y_before = float(self.data.qpos[0]), float(self.data.qpos[1])
        for _ in range(self.frame_skip):
            self.data.ctrl[self.motor] = np.clip(self.torques() / self.gear, self.ctrl_low, self.ctrl_high)
            mujoco.mj_step(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)  # the derived quantities (and accelerations) of the new state
        mujoco.mj_rnePostConstraint(self.model, self.data)
        healthy = bool(self.is_healthy)
        info = {
            "x_position": float(self.data.qpos[0]),
            "y_position": float(self.data.qpos[1]),
            "x_velocity": (float(self.data.qpos[0]) - x_before) / self.dt,
            "y_velocity": (float(self.data.qpos[1]) - y_before) / self.dt,
            "healthy": healthy,
        }
        return self._observe(action), 0.0, not healthy, False, info

    def reset_model(self) -> np.ndarray:
        noise = self._reset_noise_scale
        qpos = self.init_qpos.copy()
        qpos[7:] += self.np_random.uniform(low=-noise, high=noise, size=len(self.names))
        qvel = self.init_qvel + noise * self.np_random.standard_normal(self.model.nv)
        self.set_state(qpos, qvel)  # mj_forward
        mujoco.mj_rnePostConstraint(self.model, self.data)
        self.targets = self.default_targets.copy()
        self.builder.reset()
        return self._observe(np.zeros(len(self.names)))

    # -- exact resume: the Python-side state -------------------------------------------------------
    def python_state(self) -> dict[str, Any]:
        return {
            "targets": self.targets.tolist(),
            "last_action": self.builder.last_action.tolist(),
            "frames": [{name: v.tolist() for name, v in frame.items()} for frame in self.builder.frames],
        }

    def set_python_state(self, state: dict[str, Any]) -> None:
        self.targets = np.array(state["targets"], dtype=np.float64)
        self.builder.reset()
        self.builder.last_action = np.array(state["last_action"], dtype=np.float64)
        for frame in state["frames"]:
            self.builder.frames.append({name: np.array(v, dtype=np.float64) for name, v in frame.items()})


class AntVelocityEnv(TaskEnv):
    """reward = -|v_x - target| - 0.05 |a|^2 + 1 (healthy); a new target applies from the next step."""

    family: AntVelocityFamily

    def __init__(self, family: AntVelocityFamily, task: Task, seed: int | None = None) -> None:
        # The class directly, not gymnasium.make: no checker wrappers on the hot path.
        super().__init__(PositionAnt(robot_config(family)), family, task, seed)
        self._apply_task(self.task)

    @property
    def ant(self) -> PositionAnt:
        return cast(PositionAnt, self.env.unwrapped)

    def _apply_task(self, task: Task) -> bool:
        self.ant.command = task.params.copy()
        return False

    def _task_reward(self, action: np.ndarray, reward: float, info: dict[str, Any]) -> float:
        velocity, target = float(info["x_velocity"]), float(self.ant.command[0])
        ctrl_cost = self.family.ctrl_cost_weight * float(action @ action)
        healthy = self.family.healthy_reward * float(info["healthy"])
        info[TASK_VELOCITY] = velocity
        info["target_velocity"] = target
        info["reward_velocity"] = -abs(velocity - target)
        info["reward_ctrl"] = -ctrl_cost
        info["reward_survive"] = healthy
        return -abs(velocity - target) - ctrl_cost + healthy

    def snapshot(self) -> tuple[dict[str, Any], np.ndarray]:
        """Adds the held targets and the observation's history (frames since the reset, the last action)."""
        fields, state = super().snapshot()
        fields["ant"] = self.ant.python_state()
        return fields, state

    def restore(self, fields: dict[str, Any], state: np.ndarray) -> None:
        super().restore(fields, state)
        if "ant" in fields:
            self.ant.set_python_state(fields["ant"])
