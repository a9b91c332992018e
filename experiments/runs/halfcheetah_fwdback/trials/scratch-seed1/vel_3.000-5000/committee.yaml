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
  representative: [3.0]
  tasks: [vel_3.000]
  checkpoint: members/member_0.safetensors
  sha256: 99ffc78ff982b0249e7acafbcc5e76f4379509b1250a5a2aa596bb8f88be2e44
tasks:
- task_id: vel_3.000
  split: train
  params: [3.0]
uncovered: []
