# HalfCheetah forward and backward at a budget one 2-core machine runs in about 40 minutes: 3 arms x 3 seeds,
# 24,000 env steps per trial (8,000 per member for K=3). Far below experiments/halfcheetah_fwdback.yaml's
# 300,000: a first look at where the arms stand early in training, not the comparison at convergence.
family: halfcheetah_fwdback
seeds: [0, 1, 2]
steps: 24000
arms:
  - {name: pacman, method: gia, k: 3, epsilon: 1.0}
  - {name: kmeans, method: kmeans, k: 3, epsilon: 1.0}
  - {name: single, method: single}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 2000, matmul_dtype: auto}  # what these trials ran with (before float32 became the default): bf16 on CPUs with native bf16
save_every: 2000
cpus_per_trial: 2
evaluation: {episodes: 1, splits: [train, test], max_tasks: 10}
