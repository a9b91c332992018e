format: pacman-committee/1
family: halfcheetah_fwdback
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
  representative: [-0.6659999999999999]
  tasks: [vel_-0.666]
  checkpoint: members/member_0.safetensors
  sha256: 0012ac46378c97379230e448cf3c5df693cc6f1878bab12f29e07d426dd2544c
tasks:
- task_id: vel_-0.666
  split: train
  params: [-0.666]
uncovered: []
