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
  representative: [3.0]
  tasks: [vel_3.000]
  checkpoint: members/member_0.safetensors
  sha256: 795bc621bffc63b90121e3a51032a078dd10bbf1bc88abcb1752821666b5d67f
tasks:
- task_id: vel_3.000
  split: train
  params: [3.0]
uncovered: []
