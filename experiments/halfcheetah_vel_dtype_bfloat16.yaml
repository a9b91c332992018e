# Issue 42's same-learning check, the bfloat16 arm: the HalfCheetahVel committee (GIA, K=3, epsilon 0.5) at
# 100,000 env steps per member (300,000 in all), 3 seeds, one torch thread, hidden layers multiplied in bfloat16.
# halfcheetah_vel_dtype_float32.yaml and halfcheetah_vel_dtype_bfloat16.yaml differ in sac.matmul_dtype only;
# compare them seed by seed with
#   pacman-experiment experiments/halfcheetah_vel_dtype_bfloat16.yaml --report \
#       --out experiments/runs/halfcheetah_vel_dtype_bfloat16 --baseline experiments/runs/halfcheetah_vel_dtype_float32
# The default dtype (SACConfig.matmul_dtype) follows from that comparison (docs/experiments.md).
family: halfcheetah_vel
seeds: [0, 1, 2]
steps: 300000
arms:
  - {name: pacman, method: gia, k: 3, epsilon: 0.5}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 5000, matmul_dtype: bfloat16}
save_every: 10000
cpus_per_trial: 1
evaluation: {episodes: 3, splits: [train, test]}
