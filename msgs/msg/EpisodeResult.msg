# Summary of a finished episode, published on /pacman/episode.

# When the episode ended: simulated time in lock step with use_sim_time (the sim's /clock), else the wall clock;
# frame_id is unused.
std_msgs/Header header

# The episode's number, as its observations on /sim/observation and the actions answering them carry it.
uint32 episode

# Id of the task the episode ran: the selection's task_id, a user's label included.
string task_id

# Index of the member that acted last in the episode (-1 when no action was received).
int32 member

# Sum of rewards over the episode ("return" is a Python keyword, hence the longer name).
float64 episode_return

# Task success where the family defines one (Meta-World); false otherwise.
bool success

# Number of steps in the episode.
uint32 length
