format: pacman-committee/1
family: ant_velocity
norm: linf
epsilon: 0.228
k: 2
method: gia
seed: 0
param_dim: 1
coverage: 1.0
control_period_s: 0.05
members:
- index: 0
  name: member_0
  representative: [0.769]
  tasks: [vel_0.637, vel_0.813, vel_0.913, vel_0.607, vel_0.729, vel_0.544, vel_0.935, vel_0.816, vel_0.857,
    vel_0.730, vel_0.863, vel_0.541, vel_0.671, vel_0.647, vel_0.615, vel_0.997, vel_0.981, vel_0.686,
    vel_0.650]
  checkpoint: members/member_0.safetensors
  sha256: 716cad6adea17b33c56fe1804d8d68efc3c72655e7dd3cb2501a8452131b0894
- index: 1
  name: member_1
  representative: [0.213]
  tasks: [vel_0.270, vel_0.041, vel_0.017, vel_0.003, vel_0.034, vel_0.176, vel_0.300, vel_0.423, vel_0.028,
    vel_0.124, vel_0.384]
  checkpoint: members/member_1.safetensors
  sha256: 601c393119603b3716983299b5f4f0ded588a9d1ef289de6bd79c462015a1a5f
tasks:
- task_id: vel_0.637
  split: train
  params: [0.637]
- task_id: vel_0.270
  split: train
  params: [0.27]
- task_id: vel_0.041
  split: train
  params: [0.041]
- task_id: vel_0.017
  split: train
  params: [0.017]
- task_id: vel_0.813
  split: train
  params: [0.813]
- task_id: vel_0.913
  split: train
  params: [0.913]
- task_id: vel_0.607
  split: train
  params: [0.607]
- task_id: vel_0.729
  split: train
  params: [0.729]
- task_id: vel_0.544
  split: train
  params: [0.544]
- task_id: vel_0.935
  split: train
  params: [0.935]
- task_id: vel_0.816
  split: train
  params: [0.816]
- task_id: vel_0.003
  split: train
  params: [0.003]
- task_id: vel_0.857
  split: train
  params: [0.857]
- task_id: vel_0.034
  split: train
  params: [0.034]
- task_id: vel_0.730
  split: train
  params: [0.73]
- task_id: vel_0.176
  split: train
  params: [0.176]
- task_id: vel_0.863
  split: train
  params: [0.863]
- task_id: vel_0.541
  split: train
  params: [0.541]
- task_id: vel_0.300
  split: train
  params: [0.3]
- task_id: vel_0.423
  split: train
  params: [0.423]
- task_id: vel_0.028
  split: train
  params: [0.028]
- task_id: vel_0.124
  split: train
  params: [0.124]
- task_id: vel_0.671
  split: train
  params: [0.671]
- task_id: vel_0.647
  split: train
  params: [0.647]
- task_id: vel_0.615
  split: train
  params: [0.615]
- task_id: vel_0.384
  split: train
  params: [0.384]
- task_id: vel_0.997
  split: train
  params: [0.997]
- task_id: vel_0.981
  split: train
  params: [0.981]
- task_id: vel_0.686
  split: train
  params: [0.686]
- task_id: vel_0.650
  split: train
  params: [0.65]
uncovered: []
