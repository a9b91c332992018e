format: pacman-committee/1
family: halfcheetah_fwdback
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
  representative: [-2.189]
  tasks: [vel_-2.189]
  checkpoint: members/member_0.safetensors
  sha256: 251236654cfb3fc62470b764e35217fade28e7b0acc7d35b02d18c6480b3cbc8
tasks:
- task_id: vel_-2.189
  split: train
  params: [-2.189]
uncovered: []
