format: pacman-committee/1
family: halfcheetah_fwdback
norm: linf
epsilon: 1.0
k: 3
method: kmeans
seed: 4
param_dim: 1
coverage: 0.9
members:
- index: 0
  name: member_0
  representative: [0.6293076923076923]
  tasks: [vel_0.822, vel_0.640, vel_1.377, vel_0.262, vel_1.378, vel_0.249, vel_1.024, vel_0.883, vel_0.692,
    vel_1.113, vel_0.903]
  checkpoint: members/member_0.safetensors
  sha256: 5e31c34d3f888e0a8234451e7a7bcc587362c45fadbb0d8896e38e86d4739bbc
- index: 1
  name: member_1
  representative: [-2.338888888888888]
  tasks: [vel_-1.381, vel_-2.754, vel_-2.901, vel_-2.984, vel_-2.798, vel_-1.946, vel_-2.830, vel_-2.254]
  checkpoint: members/member_1.safetensors
  sha256: 90564928607e600b3cae31b258785f272563929cb02f957f018c40f740ef135c
- index: 2
  name: member_2
  representative: [2.381625]
  tasks: [vel_1.880, vel_2.477, vel_2.610, vel_1.895, vel_2.144, vel_2.179, vel_2.983, vel_2.885]
  checkpoint: members/member_2.safetensors
  sha256: 2acdb49c613901a704f88ff506e5abf2e064acb78e3fbefaff4432aca8f123e0
tasks:
- task_id: vel_0.822
  split: train
  params: [0.822]
- task_id: vel_-1.381
  split: train
  params: [-1.381]
- task_id: vel_-2.754
  split: train
  params: [-2.754]
- task_id: vel_-2.901
  split: train
  params: [-2.901]
- task_id: vel_1.880
  split: train
  params: [1.88]
- task_id: vel_2.477
  split: train
  params: [2.477]
- task_id: vel_0.640
  split: train
  params: [0.64]
- task_id: vel_1.377
  split: train
  params: [1.377]
- task_id: vel_0.262
  split: train
  params: [0.262]
- task_id: vel_2.610
  split: train
  params: [2.61]
- task_id: vel_1.895
  split: train
  params: [1.895]
- task_id: vel_-2.984
  split: train
  params: [-2.984]
- task_id: vel_2.144
  split: train
  params: [2.144]
- task_id: vel_-2.798
  split: train
  params: [-2.798]
- task_id: vel_1.378
  split: train
  params: [1.378]
- task_id: vel_-1.946
  split: train
  params: [-1.946]
- task_id: vel_2.179
  split: train
  params: [2.179]
- task_id: vel_0.249
  split: train
  params: [0.249]
- task_id: vel_-1.202
  split: train
  params: [-1.202]
- task_id: vel_-0.464
  split: train
  params: [-0.464]
- task_id: vel_-2.830
  split: train
  params: [-2.83]
- task_id: vel_-2.254
  split: train
  params: [-2.254]
- task_id: vel_1.024
  split: train
  params: [1.024]
- task_id: vel_0.883
  split: train
  params: [0.883]
- task_id: vel_0.692
  split: train
  params: [0.692]
- task_id: vel_-0.698
  split: train
  params: [-0.698]
- task_id: vel_2.983
  split: train
  params: [2.983]
- task_id: vel_2.885
  split: train
  params: [2.885]
- task_id: vel_1.113
  split: train
  params: [1.113]
- task_id: vel_0.903
  split: train
  params: [0.903]
uncovered: [vel_-1.202, vel_-0.464, vel_-0.698]
