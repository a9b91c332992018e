format: pacman-committee/1
family: halfcheetah_vel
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
  representative: [3.0]
  tasks: [vel_3.000]
  checkpoint: members/member_0.safetensors
  sha256: fe9c242523829a21cd3ccd514b347ac3a27f15c1938594e0bd5c7eb4d75a7396
tasks:
- task_id: vel_3.000
  split: train
  params: [3.0]
uncovered: []
