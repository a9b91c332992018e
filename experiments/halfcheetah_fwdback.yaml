# HalfCheetah forward and backward: targets in [-3, 3], where the two directions need opposite gaits (issue 18).
# PACMAN (GIA cover) against KMeans++ clusters (same K and epsilon) and one multi-task policy (K=1), same
# total env steps (300,000 per arm, 3 seeds); epsilon 1.0 as in the one-seed run that motivated the family.
# Set up like experiments/halfcheetah_vel.yaml: one torch thread per trial, trials seed by seed, K=1 before
# KMeans++, about 2 h per seed on this 2-core machine; the grid spans sessions (pacman-experiment resumes).
family: halfcheetah_fwdback
seeds: [0, 1, 2, 3, 4]  # seeds 0-2 trained with matmul_dtype auto (not recorded), 3-4 float32
steps: 300000
arms:  # in the order a seed's trials start
  - {name: pacman, method: gia, k: 3, epsilon: 1.0}
  - {name: single, method: single}
  - {name: kmeans, method: kmeans, k: 3, epsilon: 1.0}
  # equal compute: each committee trains until its training process has used as many CPU seconds as the
  # single trial at the same seed (one torch thread each; every member at most 300,000 steps). These replace
  # the *_wall arms, which took a fixed 1.75x the steps from one loaded timing (issue 30); their trials stay in
  # the run directory's history (docs/experiments.md)
  - {name: pacman_cpu, method: gia, k: 3, epsilon: 1.0, cpu_seconds_of: single}
  - {name: kmeans_cpu, method: kmeans, k: 3, epsilon: 1.0, cpu_seconds_of: single}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 5000}  # matmul_dtype float32 (the default)
save_every: 10000
cpus_per_trial: 1
evaluation: {episodes: 3, splits: [train, test]}
# 3 held-out tasks and the two ends of the range (results.json flags whether a cover holds each)
few_shot: {tasks: 3, task_ids: [vel_-3.000, vel_3.000], shots: 2, finetune_steps: [5000], episodes: 3, learning_starts: 1000}
