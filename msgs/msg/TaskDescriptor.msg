# A task the graph should perform, published on /pacman/task (reliable, transient local).
# Give at least one of task_id, parameters or description; the selector resolves them in that order
# against the committee's task family.

# Stamp of the request; frame_id is unused.
std_msgs/Header header

# Id of a task the family knows (for example "vel_1.50" or "drawer-open-v3"); empty when unknown.
string task_id

# Task family name (for example "halfcheetah_vel"); empty means the committee's own family.
string family

# Parameter vector theta of the task (a target velocity, a direction, an embedding).
# Empty when the task is given by id or by description only.
float64[] parameters

# Natural-language description, embedded by the selector when no parameters are given.
string description
