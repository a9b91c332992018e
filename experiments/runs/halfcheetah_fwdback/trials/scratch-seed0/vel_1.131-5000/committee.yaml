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
  representative: [1.1310000000000002]
  tasks: [vel_1.131]
  checkpoint: members/member_0.safetensors
  sha256: 54736f549a4a796bdd2886b28da29b041de32b85dd032a0431112ad571472c00
tasks:
- task_id: vel_1.131
  split: train
  params: [1.131]
uncovered: []
