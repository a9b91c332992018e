# HalfCheetah forward and backward: targets in [-3, 3], where the two directions need opposite gaits (issue 18).
# PACMAN (GIA cover) against KMeans++ clusters (same K and epsilon) and one multi-task policy (K=1), same
# total env steps (300,000 per arm, 3 seeds); epsilon 1.0 as in the one-seed run that motivated the family.
# Set up like experiments/halfcheetah_vel.yaml: one torch thread per trial, trials seed by seed, K=1 before
# KMeans++, about 2 h per seed on this 2-core machine; the grid spans sessions (pacman-experiment resumes).
family: halfcheetah_fwdback
seeds: [0, 1, 2]
steps: 300000
arms:  # in the order a seed's trials start
  - {name: pacman, method: gia, k: 3, epsilon: 1.0}
  - {name: single, method: single}
  - {name: kmeans, method: kmeans, k: 3, epsilon: 1.0}
  # equal wall-clock time: the batched K=3 committees trained 300,000 steps in 1/1.75 of the K=1 policy's time
  # (HalfCheetahVel seed 0, 2026-12-16: 2,396 s against 4,201 s), so they get 1.75x the steps
  - {name: pacman_wall, method: gia, k: 3, epsilon: 1.0, steps: 525000}
  - {name: kmeans_wall, method: kmeans, k: 3, epsilon: 1.0, steps: 525000}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 5000}
save_every: 10000
cpus_per_trial: 1
evaluation: {episodes: 3, splits: [train, test]}
# 3 held-out tasks and the two ends of the range (results.json flags whether a cover holds each)
few_shot: {tasks: 3, task_ids: [vel_-3.000, vel_3.000], shots: 2, finetune_steps: [5000], episodes: 3, learning_starts: 1000}
