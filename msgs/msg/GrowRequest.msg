# A request to grow the committee by one member, for a task outside every epsilon-ball, and where it stands;
# published by the selector on /pacman/grow (reliable, transient local, the last 20 requests), again at each
# change of state.

# Stamp of this state; frame_id is unused.
std_msgs/Header header

# grow_1, grow_2, ...: the selector's, in the order it asked.
string id

# The task outside the cover: its id and parameters (the new member's representative if it joins).
string task_id
float64[] parameters

# The member that serves the task meanwhile (the nearest), and its representative's distance to the task.
int32 nearest
float64 distance

# asked (waiting for pacman-ctl grow --accept), accepted, training, added, refused (the gate kept the
# nearest member), failed (the worker died or refused the task: pacman-ctl grow --retry), undone.
string state

# Fine-tuning progress: env steps done of the total.
int64 steps_done
int64 steps_total

# The new member's index once added (and while it serves), else -1.
int32 member

# The gate's mean returns on the task, the candidate's and the nearest member's (NaN before the gate).
float64 candidate_return
float64 incumbent_return

# What happens next, or why it stopped (a refusal's or a failure's reason), in one line.
string message
