format: pacman-committee/1
family: halfcheetah_fwdback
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
  representative: [-0.6659999999999999]
  tasks: [vel_-0.666]
  checkpoint: members/member_0.safetensors
  sha256: 004630e3150298ff03da663e1009788ca3c6182bf7b36d675046281ab011fc83
tasks:
- task_id: vel_-0.666
  split: train
  params: [-0.666]
uncovered: []
