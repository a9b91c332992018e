"""A robot on standard ROS messages, without ROS: the observation, the action mapping, the safe behaviour, the
input watchdog, and the task from a stream of messages.

The robot bridge (sim_bridge/robot_bridge.py) takes the sim's place in the graph. What it decides between two
messages lives here, so it is tested without DDS, one module per contract: the committee's observation, its
slices in order with the last action, projected gravity, the task, the default pose, histories and clips, and
its builder (``terms``); how one slice reads the named fields of a standard message, and the errors the ground
raises (``layout``); what command each action becomes (``command``: direct or position targets, the policy's
joint order put in the controller's); the one default pose both share (``pose``); what the robot gets while the
policy does not drive it (``safe``); a whole bridge section checked at once (``config.parse_robot``, what the
bridge and a family's environment call); when an input is too old or not a number to act on (``watchdog``);
and task parameters from a Twist or Joy stream with a member choice that holds through its noise
(``task_stream``).
"""
