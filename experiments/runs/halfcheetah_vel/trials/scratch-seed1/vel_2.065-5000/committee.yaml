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
  representative: [2.065]
  tasks: [vel_2.065]
  checkpoint: members/member_0.safetensors
  sha256: 2412089079b9e82f56d77bd9b4c51c9c80cf840044e1114751298c990c09ebe3
tasks:
- task_id: vel_2.065
  split: train
  params: [2.065]
uncovered: []
