# Meta-World MT50 on the official Phi-3 embeddings, sized for one core: the three arms of
# experiments/metaworld_mt50.yaml (gradient cover K=3 at epsilon 0.8, which covers all 30 training tasks;
# KMeans++ at the same K and epsilon; one multi-task policy) at 150,000 env steps per trial (50,000 per member
# for K=3), one torch thread per trial. The 3072-d embeddings make every update slow: measured 17-21 env
# steps/s for the K=3 trial beside other work (2026-12-16), so a K=3 trial takes over 2 h and the grid
# spans sessions (pacman-experiment resumes it). metaworld_mt50_one_core_projected.yaml is the same spec
# with sac.project_params, 5x faster. Success rate is the metric (results.json has *_success per split);
# 3 episodes per member and task. No few-shot stage.
family: metaworld_mt50_phi3
seeds: [0, 1, 2]
steps: 150000
arms:
  - {name: pacman, method: gradient, k: 3, epsilon: 0.8}
  - {name: single, method: single}
  - {name: kmeans, method: kmeans, k: 3, epsilon: 0.8}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 5000, matmul_dtype: auto}  # what these trials ran with (before float32 became the default): bf16 on CPUs with native bf16
save_every: 10000
cpus_per_trial: 1
evaluation: {episodes: 3, splits: [train, test]}
