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
  representative: [0.0]
  tasks: [vel_0.000]
  checkpoint: members/member_0.safetensors
  sha256: bd21af794e53fb53824c4158ee54c8a149efbaeb9c485d2d08ff0930720c7e1d
tasks:
- task_id: vel_0.000
  split: train
  params: [0.0]
uncovered: []
