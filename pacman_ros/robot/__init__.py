"""A robot on standard ROS messages, without ROS: the observation layout, the action mapping, the input watchdog.

The robot bridge (sim_bridge/robot_bridge.py) takes the sim's place in the graph. What it decides between two
messages lives here, so it is tested without DDS: which fields of which standard messages make the
committee's observation (``layout``), what command each action becomes (``command``), and when an input is too
old or not a number to act on (``watchdog``).
"""
