format: pacman-committee/1
family: halfcheetah_fwdback
norm: linf
epsilon: 1.0
k: 1
method: gia
seed: 4
param_dim: 1
coverage: 1.0
members:
- index: 0
  name: member_0
  representative: [-0.6659999999999999]
  tasks: [vel_-0.666]
  checkpoint: members/member_0.safetensors
  sha256: 93216c41e1f0d4b7236916a37d17351b72f1fa84d8c5978f5f9d2b6aba6cb71b
tasks:
- task_id: vel_-0.666
  split: train
  params: [-0.666]
uncovered: []
