# Which committee member serves the current task, published on /pacman/selection
# (reliable, transient local): late joiners get the current selection.

# Stamp of the selection; frame_id is unused.
std_msgs/Header header

# Id of the task the selection answers (copied from the descriptor, or resolved by the selector); the
# user's label where the descriptor gave one with parameters (see TaskDescriptor).
string task_id

# Index of the selected member, 0..K-1.
int32 member

# Name of the selected member as written in the committee manifest.
string member_name

# Distance from the task parameters to the member's representative, in the committee's norm.
float64 distance

# True when distance <= epsilon; false means no representative covers the task and the
# nearest member was used.
bool covered

# The task parameters the member is conditioned on.
float64[] parameters

# Increases by one with every new selection; lets policies tell a new selection from a repeat.
uint64 sequence
