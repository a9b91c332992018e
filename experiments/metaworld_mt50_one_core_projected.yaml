# experiments/metaworld_mt50_one_core.yaml with the task parameters projected (sac.project_params): the
# networks see each Phi-3 embedding's coordinates in the span of the 30 training tasks' (29 numbers) instead
# of its 3072, which made one K=3 update 9x cheaper here. Everything else is the same, so each trial pairs
# with the same arm and seed there:
#   pacman-experiment experiments/metaworld_mt50_one_core_projected.yaml \
#       --out experiments/runs/metaworld_mt50_one_core_projected --baseline experiments/runs/metaworld_mt50_one_core
family: metaworld_mt50_phi3
seeds: [0, 1, 2]
steps: 150000
arms:
  - {name: pacman, method: gradient, k: 3, epsilon: 0.8}
  - {name: single, method: single}
  - {name: kmeans, method: kmeans, k: 3, epsilon: 0.8}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 5000, project_params: true, matmul_dtype: auto}  # what these trials ran with (before float32 became the default): bf16 on CPUs with native bf16
save_every: 10000
cpus_per_trial: 1
evaluation: {episodes: 3, splits: [train, test]}
