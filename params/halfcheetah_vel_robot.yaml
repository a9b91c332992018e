# HalfCheetahVel committee on a robot instead of the sim: the robot bridge takes pacman_sim's place
# (docs/robot.md). The layout below rebuilds, from the stand-in robot's standard messages
# (harness/standin_robot.py), exactly the observation the committee was trained on:
# qpos[1:] (rootz, rooty, six joint angles) then qvel (root x, z and pitch velocities, six joint velocities).
#   .venv/bin/python -m harness.standin_robot &          # or your robot
#   .venv/bin/pacman-launch params/halfcheetah_vel_robot.yaml
#   .venv/bin/pacman-ctl enable                              # commands flow only from here on
/**:
  ros__parameters:
    committee: ../committees/halfcheetah_vel

pacman_robot_bridge:
  ros__parameters:
    autostart: false                          # managed: pacman-launch configures and activates it
    rate_hz: 20.0                             # HalfCheetah's control step is 0.05 s
    stale_periods: 2.0                        # an input older than two control periods stops the command
    on_stale: stop                            # stop: the safe command each tick; hold: the last command
    input_timeout: 10.0                       # configure waits this long for each topic's first message
    observation:
      slices: [root_pose, joint_positions, root_velocity, joint_velocities]
      root_pose:
        type: odometry
        topic: odom
        fields: [pose.pose.position.z, pose.pose.orientation.angle_y]   # rootz, rooty
      joint_positions:
        type: joint_state
        topic: joint_states
        field: position
        joints: [bthigh, bshin, bfoot, fthigh, fshin, ffoot]
      root_velocity:
        type: odometry
        topic: odom
        fields: [twist.twist.linear.x, twist.twist.linear.z, twist.twist.angular.y]   # forward velocity first
      joint_velocities:
        type: joint_state
        topic: joint_states
        field: velocity
        joints: [bthigh, bshin, bfoot, fthigh, fshin, ffoot]
    command:
      type: forward_command                   # std_msgs/Float64MultiArray on <controller>/commands
      controller: effort_controller
      joints: [bthigh, bshin, bfoot, fthigh, fshin, ffoot]
      scale: 1.0                              # the committee's actions are the actuators' controls, -1..1
      offset: 0.0
      lower: -1.0
      upper: 1.0
      safe: 0.0                               # sent on shutdown, on disable, and while an input is stale

pacman_selector:
  ros__parameters:
    task_id: vel_1.500

pacman_policy_0:
  ros__parameters:
    autostart: false
    member: 0
pacman_policy_1:
  ros__parameters:
    autostart: false
    member: 1
pacman_policy_2:
  ros__parameters:
    autostart: false
    member: 2
