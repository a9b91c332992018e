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
  representative: [0.0]
  tasks: [vel_0.000]
  checkpoint: members/member_0.safetensors
  sha256: 1f6a0370d3739e525c893942891f8699f6fc8b3450d515e7ef423d755bb65592
tasks:
- task_id: vel_0.000
  split: train
  params: [0.0]
uncovered: []
