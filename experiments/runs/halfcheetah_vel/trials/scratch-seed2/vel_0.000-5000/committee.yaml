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
  representative: [0.0]
  tasks: [vel_0.000]
  checkpoint: members/member_0.safetensors
  sha256: aebe9014da96b417bc140770282709b0b1123dd5b702796c42b789224a7b1e91
tasks:
- task_id: vel_0.000
  split: train
  params: [0.0]
uncovered: []
