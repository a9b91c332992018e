# HalfCheetahVel: PACMAN (GIA cover) against KMeans++ clusters (same K and epsilon) and one multi-task
# policy (K=1), same total env steps: the issue's 300,000 per arm, 3 seeds. On this 2-core machine with
# one torch thread per trial a seed takes about 2 h (K=3 committees ~25 min each: the batched ensemble
# updates all members at once; K=1 ~60 min: one update per env step), so the grid spans sessions:
# pacman-experiment resumes unfinished trials and skips finished ones. Trials start seed by seed.
family: halfcheetah_vel
seeds: [0, 1, 2]
steps: 300000
arms:  # in the order a seed's trials start: the K=1 policy, the slowest, before KMeans++
  - {name: pacman, method: gia, k: 3, epsilon: 0.5}
  - {name: single, method: single}
  - {name: kmeans, method: kmeans, k: 3, epsilon: 0.5}
  # equal wall-clock time: the batched K=3 committees trained 300,000 steps in 1/1.75 of the K=1 policy's time
  # (HalfCheetahVel seed 0, 2026-12-16: 2,396 s against 4,201 s), so they get 1.75x the steps
  - {name: pacman_wall, method: gia, k: 3, epsilon: 0.5, steps: 525000}
  - {name: kmeans_wall, method: kmeans, k: 3, epsilon: 0.5, steps: 525000}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 5000}
save_every: 10000
cpus_per_trial: 1
evaluation: {episodes: 3, splits: [train, test]}
# 3 held-out tasks and the two ends of the range. Every target in [0, 3] lies within 0.5 of a K=3 cover's
# representative, so results.json's covered flag is true for all of them; an out-of-cover target needs a
# smaller epsilon than the cover's.
few_shot: {tasks: 3, task_ids: [vel_0.000, vel_3.000], shots: 2, finetune_steps: [5000], episodes: 3, learning_starts: 1000}
