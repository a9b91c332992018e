"""AntVelocity: walk forward (world +x) at a target velocity in [0, 1] m/s; one task parameter, the target.

The ids, the splits, the labels and descriptor resolution are HalfCheetahVel's (``vel_0.500``: any in-range
target by id, an id that disagrees with its params refused), over [0, 1] m/s. The sizes are those of the
observation and the command that ``ant_robot.yaml`` defines (the environment checks them against the file
through pacman_ros.robot.config.parse_robot, so a family and a file that disagree are refused at build).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pacman_ros.tasks.family import Task
from pacman_ros.tasks.halfcheetah_vel import HalfCheetahVelFamily, velocity_task_id

ROBOT_PARAMS = Path(__file__).resolve().parents[1] / "ant_robot.yaml"
"""The robot params file that defines the observation and the command (beside the package: install it with
``pip install -e``, as docs/tasks.md does the example plugins)."""
# One frame: base_lin_vel 3, base_ang_vel 3, projected_gravity 3, velocity_command 1, joint_pos 8, joint_vel 8,
# actions 8.
FRAME = 34
HISTORY = 3  # observation.history: whole frames, oldest first


class AntVelocityFamily(HalfCheetahVelFamily):
    """Target velocities drawn uniformly from [0, 1] m/s with one seed (30 train, 20 test; ids ``vel_0.637``)."""

    name = "ant_velocity"  # the entry point's name: pyproject.toml registers the family under it
    param_dim = 1
    has_success = False
    max_episode_steps = 200
    obs_dim = FRAME * HISTORY  # 102: what ant_robot.yaml's observation gives
    action_dim = 8  # position offsets of the eight hinges, in the policy's order (hips, then ankles)
    control_period_s = 0.05  # Ant-v5: timestep 0.01 x frame_skip 5 (the stand-in's 20 Hz)
    env_class = "pacman_ant_velocity.env:AntVelocityEnv"
    param_low = 0.0
    param_high = 1.0
    labels_tasks = True
    ctrl_cost_weight = 0.05  # on the policy's action (position offsets in [-1, 1]), as HalfCheetahVel's
    healthy_reward = 1.0  # per step while the torso is within Ant-v5's healthy height (0.2 .. 1.0 m)
    robot_params: Path = ROBOT_PARAMS

    def _make(self, target: float, description: str = "") -> Task:
        text = description or f"walk forward at {abs(target):.3f} m/s"
        return Task(velocity_task_id(target), np.array([target + 0.0]), text)
