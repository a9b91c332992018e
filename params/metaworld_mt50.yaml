# Meta-World MT50 committee graph (tasks described by text: MiniLM embeddings), lock-step clock.
#   .venv/bin/pacman-launch params/metaworld_mt50.yaml
#   .venv/bin/pacman-ctl task --description "open the drawer"
/**:
  ros__parameters:
    committee: ../committees/metaworld_mt50

pacman_sim:
  ros__parameters:
    family: metaworld_mt50
    seed: 0
    mode: lockstep
    action_timeout: 1.0
    joint_states_every: 1

pacman_selector:
  ros__parameters:
    task_id: reach-v3

pacman_policy_0:
  ros__parameters:
    autostart: false                          # managed: pacman-launch configures and activates it
    member: 0
pacman_policy_1:
  ros__parameters:
    autostart: false
    member: 1
pacman_policy_2:
  ros__parameters:
    autostart: false
    member: 2
