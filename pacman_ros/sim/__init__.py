"""The simulators: one MuJoCo environment per task family behind ``TaskEnv`` (ground: no ROS, no torch).

``make_env`` builds a family's environment; the sim node (sim_bridge/) and training (pacman_ros.rl)
both step it, and the episode logic the sim node runs between two ROS messages lives in episodes.py.
"""
