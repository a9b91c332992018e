format: pacman-committee/1
family: halfcheetah_vel
norm: linf
epsilon: 1.0
k: 1
method: gia
seed: 0
param_dim: 1
coverage: 1.0
members:
- index: 0
  name: member_0
  representative: [2.065]
  tasks: [vel_2.065]
  checkpoint: members/member_0.safetensors
  sha256: c6e6cb6df2a0ea8bbf39312af33e57463a248e0cb621c63f9eeef8c7c89e4281
tasks:
- task_id: vel_2.065
  split: train
  params: [2.065]
uncovered: []
