format: pacman-committee/1
family: halfcheetah_vel
norm: linf
epsilon: 1.0
k: 1
method: gia
seed: 2
param_dim: 1
coverage: 1.0
members:
- index: 0
  name: member_0
  representative: [1.1669999999999998]
  tasks: [vel_1.167]
  checkpoint: members/member_0.safetensors
  sha256: 68c48fad22f16f870812dd0d1b5148f78ec8a463333402f142b781b5eed0bee4
tasks:
- task_id: vel_1.167
  split: train
  params: [1.167]
uncovered: []
