format: pacman-committee/1
family: halfcheetah_vel
norm: linf
epsilon: 0.5
k: 3
method: gia
seed: 1
param_dim: 1
coverage: 1.0
control_period_s: 0.05
members:
- index: 0
  name: member_0
  representative: [1.5510000000000002]
  tasks: [vel_1.911, vel_1.820, vel_1.631, vel_1.624, vel_1.268, vel_2.012, vel_1.942, vel_1.846, vel_1.151,
    vel_1.951]
  checkpoint: members/member_0.safetensors
  sha256: 6b98e639c02974265783e790332cfa75ae8251664e2f698e9d3b870e897f89d8
- index: 1
  name: member_1
  representative: [0.4535]
  tasks: [vel_0.809, vel_0.123, vel_0.050, vel_0.008, vel_0.101, vel_0.527, vel_0.899, vel_0.085, vel_0.373]
  checkpoint: members/member_1.safetensors
  sha256: 57fee1232964806ca5a820dd204092d086be8d07ee0c9b9b64fad3853a38f705
- index: 2
  name: member_2
  representative: [2.502]
  tasks: [vel_2.440, vel_2.738, vel_2.188, vel_2.805, vel_2.448, vel_2.572, vel_2.189, vel_2.590, vel_2.012,
    vel_2.992, vel_2.943, vel_2.057]
  checkpoint: members/member_2.safetensors
  sha256: de8c63fbf22b8b2f7abc7ba33774e3d7dfde481abf2fe85da4fc4e4a222d0abc
tasks:
- task_id: vel_1.911
  split: train
  params: [1.911]
- task_id: vel_0.809
  split: train
  params: [0.809]
- task_id: vel_0.123
  split: train
  params: [0.123]
- task_id: vel_0.050
  split: train
  params: [0.05]
- task_id: vel_2.440
  split: train
  params: [2.44]
- task_id: vel_2.738
  split: train
  params: [2.738]
- task_id: vel_1.820
  split: train
  params: [1.82]
- task_id: vel_2.188
  split: train
  params: [2.188]
- task_id: vel_1.631
  split: train
  params: [1.631]
- task_id: vel_2.805
  split: train
  params: [2.805]
- task_id: vel_2.448
  split: train
  params: [2.448]
- task_id: vel_0.008
  split: train
  params: [0.008]
- task_id: vel_2.572
  split: train
  params: [2.572]
- task_id: vel_0.101
  split: train
  params: [0.101]
- task_id: vel_2.189
  split: train
  params: [2.189]
- task_id: vel_0.527
  split: train
  params: [0.527]
- task_id: vel_2.590
  split: train
  params: [2.59]
- task_id: vel_1.624
  split: train
  params: [1.624]
- task_id: vel_0.899
  split: train
  params: [0.899]
- task_id: vel_1.268
  split: train
  params: [1.268]
- task_id: vel_0.085
  split: train
  params: [0.085]
- task_id: vel_0.373
  split: train
  params: [0.373]
- task_id: vel_2.012
  split: train
  params: [2.012]
- task_id: vel_1.942
  split: train
  params: [1.942]
- task_id: vel_1.846
  split: train
  params: [1.846]
- task_id: vel_1.151
  split: train
  params: [1.151]
- task_id: vel_2.992
  split: train
  params: [2.992]
- task_id: vel_2.943
  split: train
  params: [2.943]
- task_id: vel_2.057
  split: train
  params: [2.057]
- task_id: vel_1.951
  split: train
  params: [1.951]
uncovered: []
