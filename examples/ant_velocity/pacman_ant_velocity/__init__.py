"""An example task family plugin for pacman-ros: Gymnasium's Ant-v5 on position targets, a forward velocity as the task.

``family.py`` is the family (the tasks, their parameter and the sizes; no simulator import: the selector loads
it without MuJoCo), ``env.py`` its environment (a ``pacman_ros.sim.env.TaskEnv``), ``messages.py`` the robot's
standard messages made from the MuJoCo state (message-like objects, no ROS). The observation and the command
are defined once, in the robot params file ``ant_robot.yaml`` beside this package: the environment builds its
observation from that file's ``pacman_robot_bridge`` section with pacman_ros.robot's ObservationBuilder, the
robot bridge builds its own from the same section. The entry point in pyproject.toml registers the family;
nothing in pacman-ros names it.
"""
