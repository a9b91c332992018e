# A task the graph should perform, published on /pacman/task (reliable, transient local).
# Give at least one of task_id, parameters or description. The selector resolves them against the
# committee's task family, first match wins:
# 1. task_id and parameters: in a parametric family (halfcheetah_vel, halfcheetah_fwdback, humanoid_dir)
#    an id outside the family's own ids ("vel_...", "dir_...", any case) is the user's label: the task
#    comes from the parameters and the label rides on the selection (CommitteeSelection) and the
#    episode results (EpisodeResult). An id the family knows must agree with the parameters, or the
#    descriptor is refused with the reason. The Meta-World families know only their 50 ids and refuse
#    any other.
# 2. task_id alone: the family's task of that id; a description is ignored.
# 3. parameters alone: the family's task for them (Meta-World: labelled with the nearest known task).
# 4. description alone: text-described families (metaworld_mt50, metaworld_mt50_phi3) resolve the
#    task from the words; the others refuse it.

# Stamp of the request; frame_id is unused.
std_msgs/Header header

# Id of a task the family knows (for example "vel_1.50" or "drawer-open-v3"), or, given with parameters in
# a parametric family, the user's own label for their task (at most 64 printable characters); may be empty.
string task_id

# Task family name (for example "halfcheetah_vel"); empty means the committee's own family.
string family

# Parameter vector theta of the task (a target velocity, a direction, an embedding).
# Empty when the task is given by id or by description only.
float64[] parameters

# Natural-language description: resolves the task when neither task_id nor parameters is given; with
# parameters it is kept as the task's description.
string description
