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
  representative: [1.1310000000000002]
  tasks: [vel_1.131]
  checkpoint: members/member_0.safetensors
  sha256: 51f85c8c957f25237f409462a0b09cf5a40f222fe10d9750f56b1aeee4fadfcf
tasks:
- task_id: vel_1.131
  split: train
  params: [1.131]
uncovered: []
