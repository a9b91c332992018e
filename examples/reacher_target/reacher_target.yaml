# ReacherTarget committee graph, lock-step clock: a task family of one's own, served by the stock nodes.
#   pacman-launch reacher_target.yaml        (in this folder, after pacman-train ... --out committee)
# One section per node (node_name: ros__parameters: ...); /** holds what every node shares.
# Relative paths are relative to the directory pacman-launch runs in.
/**:
  ros__parameters:
    committee: committee                      # what pacman-train --out wrote: committee.yaml + one checkpoint per member

pacman_sim:
  ros__parameters:
    family: reacher_target                    # the plugin's entry-point name; must be the committee's family
    seed: 0                                   # seed of the first reset
    mode: lockstep                            # one env step per answering action

pacman_selector:
  ros__parameters:
    task_id: target_00                        # task selected at start-up (empty: wait for /pacman/task)

pacman_policy_0:
  ros__parameters:
    autostart: false                          # managed: pacman-launch configures and activates it
    member: 0
    checkpoint: ""                            # empty: the checkpoint the committee manifest names
pacman_policy_1:
  ros__parameters:
    autostart: false
    member: 1
    checkpoint: ""
