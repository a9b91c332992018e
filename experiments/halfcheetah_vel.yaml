# HalfCheetahVel: PACMAN (GIA cover) against KMeans++ clusters (same K and epsilon) and one multi-task
# policy (K=1), same total env steps: the issue's 300,000 per arm, 3 seeds. On this 2-core machine with
# one torch thread per trial a seed takes about 2 h (K=3 committees ~25 min each: the batched ensemble
# updates all members at once; K=1 ~60 min: one update per env step), so the grid spans sessions:
# pacman-experiment resumes unfinished trials and skips finished ones. Trials start seed by seed.
family: halfcheetah_vel
seeds: [0, 1, 2]  # trained with matmul_dtype auto (not recorded); the *_cpu arms float32
steps: 300000
arms:  # in the order a seed's trials start: the K=1 policy, the slowest, before KMeans++
  - {name: pacman, method: gia, k: 3, epsilon: 0.5}
  - {name: single, method: single}
  - {name: kmeans, method: kmeans, k: 3, epsilon: 0.5}
  # equal compute: each committee trains until its training process has used as many CPU seconds as the
  # single trial at the same seed (one torch thread each; every member at most 300,000 steps). These replace
  # the *_wall arms, which took a fixed 1.75x the steps from one loaded timing (issue 30); their trials stay in
  # the run directory's history (docs/experiments.md)
  - {name: pacman_cpu, method: gia, k: 3, epsilon: 0.5, cpu_seconds_of: single}
  - {name: kmeans_cpu, method: kmeans, k: 3, epsilon: 0.5, cpu_seconds_of: single}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 5000}  # matmul_dtype float32 (the default)
save_every: 10000
cpus_per_trial: 1
evaluation: {episodes: 3, splits: [train, test]}
# 3 held-out tasks and the two ends of the range. Every target in [0, 3] lies within 0.5 of a K=3 cover's
# representative, so results.json's covered flag is true for all of them; an out-of-cover target needs a
# smaller epsilon than the cover's.
few_shot: {tasks: 3, task_ids: [vel_0.000, vel_3.000], shots: 2, finetune_steps: [5000], episodes: 3, learning_starts: 1000}
