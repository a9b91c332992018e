format: pacman-committee/1
family: halfcheetah_fwdback
norm: linf
epsilon: 1.0
k: 1
method: gia
seed: 4
param_dim: 1
coverage: 1.0
members:
- index: 0
  name: member_0
  representative: [1.1310000000000002]
  tasks: [vel_1.131]
  checkpoint: members/member_0.safetensors
  sha256: bfcfb8f3e1ecfdd39ce757d3d99da38891ae4d3c74161ef04765faaad9661cc7
tasks:
- task_id: vel_1.131
  split: train
  params: [1.131]
uncovered: []
