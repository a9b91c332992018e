format: pacman-committee/1
family: halfcheetah_fwdback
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
  representative: [-3.0]
  tasks: [vel_-3.000]
  checkpoint: members/member_0.safetensors
  sha256: add4ee77a8d0285c05acaf3bdf5164db6d95f0fbc5e6d21125b63414b7f6a2f7
tasks:
- task_id: vel_-3.000
  split: train
  params: [-3.0]
uncovered: []
