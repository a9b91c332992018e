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
  representative: [-3.0]
  tasks: [vel_-3.000]
  checkpoint: members/member_0.safetensors
  sha256: a4f0f7005ae26d5ecf603fd5e2c0166bc4b17f6487861faa6a3bcc73644714c1
tasks:
- task_id: vel_-3.000
  split: train
  params: [-3.0]
uncovered: []
