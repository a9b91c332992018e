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
  representative: [-3.0]
  tasks: [vel_-3.000]
  checkpoint: members/member_0.safetensors
  sha256: 17df5888b2a4efa5244293c14d0ccf323f68192cd924d0ed8662f5fb9cde9f4e
tasks:
- task_id: vel_-3.000
  split: train
  params: [-3.0]
uncovered: []
