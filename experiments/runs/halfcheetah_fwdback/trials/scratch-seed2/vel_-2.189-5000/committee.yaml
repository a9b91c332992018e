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
  representative: [-2.189]
  tasks: [vel_-2.189]
  checkpoint: members/member_0.safetensors
  sha256: ff80d63b856d536b3841075e3b43b630a5f0bb38c5c914bc0b8f4bf1fd854348
tasks:
- task_id: vel_-2.189
  split: train
  params: [-2.189]
uncovered: []
