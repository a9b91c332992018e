format: pacman-committee/1
family: halfcheetah_vel
norm: linf
epsilon: 0.5
k: 3
method: gia
seed: 2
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
  sha256: c11d30e094a3e84d5c494ac6c9e62629c74c0fd6ac7855e262c68e7787ad23c1
- index: 1
  name: member_1
  representative: [0.4535]
  tasks: [vel_0.809, vel_0.123, vel_0.050, vel_0.008, vel_0.101, vel_0.527, vel_0.899, vel_0.085, vel_0.373]
  checkpoint: members/member_1.safetensors
  sha256: 5b57763569a2d8efe63e1297eef5105143b180ffab2bae9311d7f33a55d90295
- index: 2
  name: member_2
  representative: [2.502]
  tasks: [vel_2.440, vel_2.738, vel_2.188, vel_2.805, vel_2.448, vel_2.572, vel_2.189, vel_2.590, vel_2.012,
    vel_2.992, vel_2.943, vel_2.057]
  checkpoint: members/member_2.safetensors
  sha256: b2558a57010b20ca17e35b4e3cd256dfbf23f4aa527897978c7874c925e8fb14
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
