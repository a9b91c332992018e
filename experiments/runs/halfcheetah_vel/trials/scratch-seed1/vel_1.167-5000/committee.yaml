format: pacman-committee/1
family: halfcheetah_vel
norm: linf
epsilon: 1.0
k: 1
method: gia
seed: 1
param_dim: 1
coverage: 1.0
members:
- index: 0
  name: member_0
  representative: [1.1669999999999998]
  tasks: [vel_1.167]
  checkpoint: members/member_0.safetensors
  sha256: 0b5b07cc4ab63847eb8dc86049e3177f06a783dab9900c121b555bd5e5213662
tasks:
- task_id: vel_1.167
  split: train
  params: [1.167]
uncovered: []
