# A control command from a policy member, published on /pacman/action.

# Stamp of the action; frame_id is unused.
std_msgs/Header header

# Episode of the observation this action answers.
uint32 episode

# Step of the observation this action answers.
uint32 step

# Index of the committee member that computed the action.
int32 member

# The action vector, in the environment's action space (the sim clips it).
float64[] action
