# Meta-World MT50 on the official Phi-3 embeddings (3072-d): gradient coverage (the official K=3,
# epsilon 0.8 covers all 30 training tasks) against KMeans++ clusters at the same K and epsilon, and K=1.
# The seed's comparison was at 125K and 250K steps per cluster with MOORE; this spec trains SAC members
# (our trainer) at 750k env steps per trial (250k per member). Success rate is the metric (results.json
# has *_success per split). Meta-World resumes continue but not bit for bit (docs/experiments.md).
family: metaworld_mt50_phi3
seeds: [0, 1, 2, 3, 4]
steps: 750000
arms:
  - {name: pacman, method: gradient, k: 3, epsilon: 0.8}
  - {name: kmeans, method: kmeans, k: 3, epsilon: 0.8}
  - {name: single, method: single}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 5000}
save_every: 25000
cpus_per_trial: 2
evaluation: {episodes: 10, splits: [train, test]}
few_shot: {tasks: 20, shots: 3, finetune_steps: [10000, 50000], episodes: 10, learning_starts: 2000}
