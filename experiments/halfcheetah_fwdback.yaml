# HalfCheetah forward and backward: targets in [-3, 3], where the two directions need opposite gaits (issue 18).
# PACMAN (GIA cover) against KMeans++ clusters (same K and epsilon) and one multi-task policy (K=1), same
# total env steps; epsilon 1.0 as in the one-seed run that motivated the family. Sized like
# experiments/halfcheetah_vel.yaml (3 arms x 5 seeds x 300k env steps): run it beside that spec, a few
# trials at a time, or on a Ray cluster with --address. Not run in the tests.
family: halfcheetah_fwdback
seeds: [0, 1, 2, 3, 4]
steps: 300000
arms:
  - {name: pacman, method: gia, k: 3, epsilon: 1.0}
  - {name: kmeans, method: kmeans, k: 3, epsilon: 1.0}
  - {name: single, method: single}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 5000}
save_every: 10000
cpus_per_trial: 2
evaluation: {episodes: 5, splits: [train, test]}
few_shot: {tasks: 10, shots: 3, finetune_steps: [2000, 5000, 10000], episodes: 5, learning_starts: 1000}
