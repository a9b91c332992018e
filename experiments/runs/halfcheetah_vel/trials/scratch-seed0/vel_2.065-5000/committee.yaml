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
  representative: [2.065]
  tasks: [vel_2.065]
  checkpoint: members/member_0.safetensors
  sha256: f6b1cdaba4f77c290a8f554bd34410b4e844b43d0ad124c24f467423e655a998
tasks:
- task_id: vel_2.065
  split: train
  params: [2.065]
uncovered: []
