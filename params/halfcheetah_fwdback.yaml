# HalfCheetah forward/backward committee graph (targets in [-3, 3] m/s), lock-step clock.
#   .venv/bin/pacman-launch params/halfcheetah_fwdback.yaml       (from the repository root)
# One section per node (node_name: ros__parameters: ...); /** holds what every node shares.
# A relative committee path is relative to this file (pacman-launch resolves it; a node started by hand
# with --params-file resolves it from its working directory: give it -p committee:=... there).
/**:
  ros__parameters:
    committee: ../committees/halfcheetah_fwdback # committee.yaml + one checkpoint per member

pacman_sim:
  ros__parameters:
    family: halfcheetah_fwdback               # must be the committee's family
    seed: 0                                   # seed of the first reset
    mode: lockstep                            # one env step per answering action
    action_timeout: 0.5                       # s without an answer before the observation is sent again
    joint_states_every: 1                     # /sim/joint_states every N steps (0: never)

pacman_selector:
  ros__parameters:
    task_id: vel_-2.254                       # task selected at start-up (empty: wait for /pacman/task)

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
pacman_policy_2:
  ros__parameters:
    autostart: false
    member: 2
    checkpoint: ""
