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
  representative: [0.405]
  tasks: [vel_0.405]
  checkpoint: members/member_0.safetensors
  sha256: 6fcc0c39cd0d9ff2b804be485cf9623335dd392e9045a2d79e4e838d7499063a
tasks:
- task_id: vel_0.405
  split: train
  params: [0.405]
uncovered: []
