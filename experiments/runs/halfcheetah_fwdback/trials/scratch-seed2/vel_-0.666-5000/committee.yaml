format: pacman-committee/1
family: halfcheetah_fwdback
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
  representative: [-0.6659999999999999]
  tasks: [vel_-0.666]
  checkpoint: members/member_0.safetensors
  sha256: a3de80b49eb25095e16712cb30235569ebefe832e7a1f6f47a237b8d360cc6e3
tasks:
- task_id: vel_-0.666
  split: train
  params: [-0.666]
uncovered: []
