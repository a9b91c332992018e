# The ant_velocity committee on a robot: the Ant-v5 stand-in (tests/robot/ant_standin.py) or a quadruped like it.
# The pacman_robot_bridge section is THE definition of the observation and the command: the family's training
# environment (pacman_ant_velocity/env.py) builds its observation from this very section with
# pacman_ros.robot.config.parse_robot and terms.ObservationBuilder, so what the members trained on is what the
# bridge builds from the robot's standard messages, value for value.
#   .venv/bin/python -m tests.robot.ant_standin &              # the stand-in: joint_states, imu, odom; PD kp 100, kd 15
#   .venv/bin/pacman-launch examples/ant_velocity/ant_robot.yaml
#   .venv/bin/pacman-ctl enable                                # commands flow only from here on
#
# The observation (34 values a frame, 3 frames oldest first: 102), Isaac Lab's flat velocity task with one command:
#   base_lin_vel 3 | base_ang_vel 3 | projected_gravity 3 | velocity_command 1 | joint_pos 8 | joint_vel 8 | actions 8
# The policy orders its joints as Isaac Lab does (all hips, then all ankles); the controller and the stand-in's
# JointState go leg by leg (the MJCF order). Joints are looked up by name; the action is put in the controller's
# order by name.
/**:
  ros__parameters:
    committee: committee                      # relative to this file: examples/ant_velocity/committee

pacman_robot_bridge:
  ros__parameters:
    autostart: false                          # managed: pacman-launch configures and activates it
    rate_hz: 20.0                             # the members' control period: Ant-v5's 0.01 s x frame_skip 5
    stale_periods: 2.0
    on_stale: stop                            # stop: the safe behaviour (hold_position) while an input is stale
    input_timeout: 10.0
    default_pose:                             # Ant-v5's ant.xml init_qpos (the stand-in's initial pose)
      hip_1: 0.0
      ankle_1: 1.0
      hip_2: 0.0
      ankle_2: -1.0
      hip_3: 0.0
      ankle_3: -1.0
      hip_4: 0.0
      ankle_4: 1.0
    observation:
      history: 3                              # the whole observation, 3 frames: t-2, t-1, t
      order: oldest_first
      slices: [base_lin_vel, base_ang_vel, projected_gravity, velocity_command, joint_pos, joint_vel, actions]
      base_lin_vel:                           # 3: the torso's velocity in its own frame (Odometry's twist, REP 105)
        type: odometry
        topic: odom
        fields: [twist.twist.linear.x, twist.twist.linear.y, twist.twist.linear.z]
      base_ang_vel:                           # 3: the IMU's rates, torso frame
        type: imu
        topic: imu
        fields: [angular_velocity.x, angular_velocity.y, angular_velocity.z]
      projected_gravity:                      # 3: R(q)^T (0, 0, -1) from the IMU's orientation
        type: imu
        topic: imu
        term: projected_gravity
      velocity_command:                       # 1: the task parameter, the target forward velocity (m/s), mid-vector
        type: task
      joint_pos:                              # 8: q - default_pose, in the policy's order
        type: joint_state
        topic: joint_states
        field: position
        joints: [hip_1, hip_2, hip_3, hip_4, ankle_1, ankle_2, ankle_3, ankle_4]
        offset: default_pose
      joint_vel:                              # 8: rad/s, in the policy's order
        type: joint_state
        topic: joint_states
        field: velocity
        joints: [hip_1, hip_2, hip_3, hip_4, ankle_1, ankle_2, ankle_3, ankle_4]
      actions:                                # 8: the last action, as the policy gave it (policy order, before scale)
        type: last_action
    command:
      type: forward_command                   # std_msgs/Float64MultiArray on position_controller/commands
      controller: position_controller
      mode: position                          # target = clip(default_pose + scale * action, lower, upper)
      joints: [hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3, hip_4, ankle_4]          # the controller's (MJCF)
      policy_joints: [hip_1, hip_2, hip_3, hip_4, ankle_1, ankle_2, ankle_3, ankle_4]   # the policy's (Isaac Lab)
      scale: 0.5                              # rad per unit of action
      # the MJCF joint ranges, controller order: hips +-30 degrees, ankles 30..70 degrees (ankles 2 and 3 negative)
      lower: [-0.5235987755982988, 0.5235987755982988, -0.5235987755982988, -1.2217304763960306,
              -0.5235987755982988, -1.2217304763960306, -0.5235987755982988, 0.5235987755982988]
      upper: [0.5235987755982988, 1.2217304763960306, 0.5235987755982988, -0.5235987755982988,
              0.5235987755982988, -0.5235987755982988, 0.5235987755982988, 1.2217304763960306]
      safe: hold_position                     # hold the pose measured when the safe behaviour took over

pacman_selector:
  ros__parameters:
    task_id: vel_0.500

pacman_policy_0:
  ros__parameters:
    autostart: false
    member: 0
pacman_policy_1:
  ros__parameters:
    autostart: false
    member: 1
