format: pacman-committee/1
family: halfcheetah_fwdback
norm: linf
epsilon: 1.0
k: 1
method: gia
seed: 3
param_dim: 1
coverage: 1.0
members:
- index: 0
  name: member_0
  representative: [3.0]
  tasks: [vel_3.000]
  checkpoint: members/member_0.safetensors
  sha256: f037780e70b3eacaf64f6988e29b407409be9267287d700108c35ee9bfa8b077
tasks:
- task_id: vel_3.000
  split: train
  params: [3.0]
uncovered: []
