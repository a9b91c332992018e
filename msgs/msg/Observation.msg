# One state of the simulated environment, published on /sim/observation.

# Stamp of the simulation step; frame_id is unused.
std_msgs/Header header

# Episode counter since the sim node started, from 0.
uint32 episode

# Step within the episode: 0 is the state after reset; the action answering it carries step 0.
uint32 step

# The observation vector the policies act on.
float64[] observation

# Reward of the transition that led to this state (0 after reset).
float64 reward

# The episode ended in a terminal state.
bool terminated

# The episode was cut (time limit, or ended by the sim for a fault such as NaN).
bool truncated

# Task success flag where the family defines one (Meta-World); false otherwise.
bool success
