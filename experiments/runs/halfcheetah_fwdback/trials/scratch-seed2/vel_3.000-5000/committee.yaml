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
  representative: [3.0]
  tasks: [vel_3.000]
  checkpoint: members/member_0.safetensors
  sha256: 66cb2bc73955d7dc6655e6dd003da83b8da6240a2abaca43cdc3e073f6545b20
tasks:
- task_id: vel_3.000
  split: train
  params: [3.0]
uncovered: []
