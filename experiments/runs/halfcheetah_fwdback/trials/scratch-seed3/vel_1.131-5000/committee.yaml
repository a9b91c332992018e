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
  representative: [1.1310000000000002]
  tasks: [vel_1.131]
  checkpoint: members/member_0.safetensors
  sha256: 5875d1a5dba9580970a2669049e68ccacb953433b4aba048ee3a9320e068b1d5
tasks:
- task_id: vel_1.131
  split: train
  params: [1.131]
uncovered: []
