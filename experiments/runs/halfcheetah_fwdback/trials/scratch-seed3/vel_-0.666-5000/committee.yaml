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
  representative: [-0.6659999999999999]
  tasks: [vel_-0.666]
  checkpoint: members/member_0.safetensors
  sha256: c5d395a2a903b75665f7a043d3a1568342809ef8c422189a824fd0e2a60142a4
tasks:
- task_id: vel_-0.666
  split: train
  params: [-0.666]
uncovered: []
