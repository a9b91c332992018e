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
  representative: [3.0]
  tasks: [vel_3.000]
  checkpoint: members/member_0.safetensors
  sha256: 0bc367c2f15383d06fc416cd456150eb9992bb880d141ac2a93b8af3c825ef8c
tasks:
- task_id: vel_3.000
  split: train
  params: [3.0]
uncovered: []
