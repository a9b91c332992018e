# The learner change of issue 14, measured side by side: experiments/halfcheetah_vel.yaml's pacman and single
# arms (same seeds, same 300,000 env steps, same evaluation and few-shot stage) with layer-normalised critics
# (sac.critic_layer_norm, as in RLPD: Ball et al., 2023). Compare each trial with the same arm and seed in
# experiments/runs/halfcheetah_vel; the change is kept as a default only if it wins there.
family: halfcheetah_vel
seeds: [0, 1, 2]
steps: 300000
arms:
  - {name: pacman, method: gia, k: 3, epsilon: 0.5}
  - {name: single, method: single}
sac: {hidden: [256, 256], batch_size: 256, learning_starts: 5000, critic_layer_norm: true, matmul_dtype: auto}  # what these trials ran with (before float32 became the default): bf16 on CPUs with native bf16
save_every: 10000
cpus_per_trial: 1
evaluation: {episodes: 3, splits: [train, test]}
few_shot: {tasks: 3, task_ids: [vel_0.000, vel_3.000], shots: 2, finetune_steps: [5000], episodes: 3, learning_starts: 1000}
