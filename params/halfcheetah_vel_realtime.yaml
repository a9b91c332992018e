# HalfCheetahVel committee graph, real-time clock: 20 Hz (HalfCheetah's control step is 0.05 s of
# simulated time), zero-order hold of the last action, watchdog applying zeros after 0.1 s.
#   .venv/bin/pacman-launch params/halfcheetah_vel_realtime.yaml
/**:
  ros__parameters:
    committee: ../committees/halfcheetah_vel

pacman_sim:
  ros__parameters:
    family: halfcheetah_vel
    seed: 0
    mode: realtime
    rate_hz: 20.0                             # control steps per second of wall-clock time
    watchdog_timeout: 0.1                     # s without a new action before the safe action (>= 1/rate_hz)
    joint_states_every: 1

pacman_selector:
  ros__parameters:
    task_id: vel_1.500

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
