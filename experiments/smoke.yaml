# A tiny experiment for make test: 2 arms x 2 seeds, a few hundred env steps, HalfCheetahVel.
# It checks the machinery (Ray, resume, evaluation, report), not the method: nothing learns in 400 steps.
family: halfcheetah_vel
seeds: [0, 1]
steps: 400              # env steps per trial, all members together (pacman: 200 per member)
arms:
  - {name: pacman, method: gia, k: 2, epsilon: 0.8}
  - {name: single, method: single}
sac: {hidden: [32, 32], batch_size: 32, learning_starts: 50}
save_every: 50          # per member: a killed worker loses at most 50 steps
cpus_per_trial: 1
evaluation: {episodes: 1, splits: [train, test], max_tasks: 3}
few_shot: {tasks: 1, task_ids: [], shots: 1, finetune_steps: [60], episodes: 1, learning_starts: 20}
