# Humanoid direction on one core in about an hour and a half: the PACMAN committee alone (GIA, K=3,
# epsilon 0.5 over the (cos a, sin a) task parameters), one seed, 300,000 env steps (100,000 per
# member). Far below what Humanoid needs to walk (humanoid_dir.yaml, 1.5M per trial, is sized for a Ray cluster): it answers
# whether the members start moving in their commanded directions. results.json has each task's
# velocity along its direction (mean_velocity), velocity_<split>.png draws it.
family: humanoid_dir
seeds: [0]
steps: 300000
arms:
  - {name: pacman, method: gia, k: 3, epsilon: 0.5}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 10000, matmul_dtype: auto}  # what these trials ran with (before float32 became the default): bf16 on CPUs with native bf16
save_every: 10000
cpus_per_trial: 1
evaluation: {episodes: 3, splits: [train, test]}
