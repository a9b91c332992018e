format: pacman-committee/1
family: halfcheetah_fwdback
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
  representative: [-3.0]
  tasks: [vel_-3.000]
  checkpoint: members/member_0.safetensors
  sha256: 0d941cec80fca562a2ae8a3a04784fc92f31fb133d092c8109f6984d26c94070
tasks:
- task_id: vel_-3.000
  split: train
  params: [-3.0]
uncovered: []
