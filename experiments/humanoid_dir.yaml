# Humanoid direction tasks (2-d direction parameters): PACMAN (GIA, exact for d <= 3) against KMeans++ and
# K=1. Humanoid steps ~6x slower than HalfCheetah (3,100 random steps/s): sized at 3 seeds x 1.5M env steps
# per trial (500k per member). For a Ray cluster (--address); not run in the tests.
family: humanoid_dir
seeds: [0, 1, 2]
steps: 1500000
arms:
  - {name: pacman, method: gia, k: 3, epsilon: 0.5}
  - {name: kmeans, method: kmeans, k: 3, epsilon: 0.5}
  - {name: single, method: single}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 10000}
save_every: 25000
cpus_per_trial: 2
evaluation: {episodes: 5, splits: [train, test]}
few_shot: {tasks: 10, shots: 3, finetune_steps: [5000, 20000], episodes: 5, learning_starts: 2000}
