format: pacman-committee/1
family: halfcheetah_vel
norm: linf
epsilon: 1.0
k: 1
method: gia
seed: 0
param_dim: 1
coverage: 1.0
members:
- index: 0
  name: member_0
  representative: [1.1669999999999998]
  tasks: [vel_1.167]
  checkpoint: members/member_0.safetensors
  sha256: 51d1267c060d7a47cee233d675b7d144b41b4377c0565bd9f245497c022b2031
tasks:
- task_id: vel_1.167
  split: train
  params: [1.167]
uncovered: []
