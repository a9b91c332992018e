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
  representative: [-3.0]
  tasks: [vel_-3.000]
  checkpoint: members/member_0.safetensors
  sha256: 839814c888f06312e72f0cd73981d88f8c54258dd0fb5627e7368885d96153c7
tasks:
- task_id: vel_-3.000
  split: train
  params: [-3.0]
uncovered: []
