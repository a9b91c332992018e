# HalfCheetahVel: PACMAN (GIA cover) against KMeans++ clusters (same K and epsilon) and one multi-task
# policy (K=1), same total env steps. Sized for a real run: 3 arms x 5 seeds x 300k env steps (100k per
# member for K=3) is about 15 trials' worth of pacman-train at ~280 env steps/s on 2 cores (about 5 h per
# trial on one core pair); spread over a Ray cluster with --address. Not run in the tests.
family: halfcheetah_vel
seeds: [0, 1, 2, 3, 4]
steps: 300000
arms:
  - {name: pacman, method: gia, k: 3, epsilon: 0.5}
  - {name: kmeans, method: kmeans, k: 3, epsilon: 0.5}
  - {name: single, method: single}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 5000}
save_every: 10000
cpus_per_trial: 2
evaluation: {episodes: 5, splits: [train, test]}
# held-out tasks; the family's test split lies inside [0, 3] like the training one, so every task the
# cover misses shows up as covered: false in results.json
few_shot: {tasks: 10, shots: 3, finetune_steps: [2000, 5000, 10000], episodes: 5, learning_starts: 1000}
