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
  representative: [-2.189]
  tasks: [vel_-2.189]
  checkpoint: members/member_0.safetensors
  sha256: 3611c93895acb0974f8a2dfa2d2adb5c3a4da5e1dd7dd08f2e091b9fdc47d3bd
tasks:
- task_id: vel_-2.189
  split: train
  params: [-2.189]
uncovered: []
