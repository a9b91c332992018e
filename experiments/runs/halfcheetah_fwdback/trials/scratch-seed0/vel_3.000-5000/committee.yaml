format: pacman-committee/1
family: halfcheetah_fwdback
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
  representative: [3.0]
  tasks: [vel_3.000]
  checkpoint: members/member_0.safetensors
  sha256: 1c107e15a13ab3ff73fa242ad4dc69978f18ee9d0520f4d493ced8c537cf6002
tasks:
- task_id: vel_3.000
  split: train
  params: [3.0]
uncovered: []
