format: pacman-committee/1
family: halfcheetah_vel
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
  representative: [3.0]
  tasks: [vel_3.000]
  checkpoint: members/member_0.safetensors
  sha256: 346ebd1c255508637504e0ac65136269784cfb73a48a163ecc62fe237f43b191
tasks:
- task_id: vel_3.000
  split: train
  params: [3.0]
uncovered: []
