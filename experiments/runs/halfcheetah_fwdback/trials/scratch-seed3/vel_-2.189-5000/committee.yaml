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
  representative: [-2.189]
  tasks: [vel_-2.189]
  checkpoint: members/member_0.safetensors
  sha256: 5ac2274517d2e647ccd48a8a34adc3dcecf93a8e5690136d3484cdf757d4e862
tasks:
- task_id: vel_-2.189
  split: train
  params: [-2.189]
uncovered: []
