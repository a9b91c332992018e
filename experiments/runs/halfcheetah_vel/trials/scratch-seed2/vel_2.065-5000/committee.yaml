format: pacman-committee/1
family: halfcheetah_vel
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
  representative: [2.065]
  tasks: [vel_2.065]
  checkpoint: members/member_0.safetensors
  sha256: 979b99d7c431defb1337fce2d258484c1eae34edbdaed51bf5a2491b4731e1df
tasks:
- task_id: vel_2.065
  split: train
  params: [2.065]
uncovered: []
