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
  representative: [0.405]
  tasks: [vel_0.405]
  checkpoint: members/member_0.safetensors
  sha256: 91cac00bd08795edc4aab8ee61615bb59c2476b75c9b7794502741813ea540f1
tasks:
- task_id: vel_0.405
  split: train
  params: [0.405]
uncovered: []
