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
  representative: [0.405]
  tasks: [vel_0.405]
  checkpoint: members/member_0.safetensors
  sha256: 588387f7680872f7af2e0d496f58de040e7b17c7460a14a108ae1b8fdbd4d1fa
tasks:
- task_id: vel_0.405
  split: train
  params: [0.405]
uncovered: []
