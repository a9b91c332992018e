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
  representative: [1.1310000000000002]
  tasks: [vel_1.131]
  checkpoint: members/member_0.safetensors
  sha256: 874cdee3ad1419e2de863d2a7a4e2bcfeac00f980cc280c6de0ada6f98aa31a2
tasks:
- task_id: vel_1.131
  split: train
  params: [1.131]
uncovered: []
