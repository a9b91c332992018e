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
  representative: [-2.189]
  tasks: [vel_-2.189]
  checkpoint: members/member_0.safetensors
  sha256: 0de850b09f8a3af6b06cce9e262ec8f61f2eadb018bd49e72a3f11884fcf4156
tasks:
- task_id: vel_-2.189
  split: train
  params: [-2.189]
uncovered: []
