format: pacman-committee/1
family: humanoid_dir
norm: linf
epsilon: 0.5
k: 3
method: gia
seed: 0
param_dim: 2
coverage: 0.8
members:
- index: 0
  name: member_0
  representative: [0.5234289258056086, -0.5515789990111136]
  tasks: [dir_313, dir_354, dir_273, dir_291, dir_353, dir_292, dir_278, dir_316, dir_290, dir_350, dir_310]
  checkpoint: members/member_0.safetensors
  sha256: 3b5c77f3100c020d5762f790e3467b59efcf580e030cbc0057b6858db51c69ec
- index: 1
  name: member_1
  representative: [-0.5265407845183633, -0.6275068715971331]
  tasks: [dir_265, dir_229, dir_219, dir_204, dir_214, dir_235, dir_195]
  checkpoint: members/member_1.safetensors
  sha256: 2bfcaf63a87b4406e809891a40e59d904a2d781e6f3cc06645cb409faf7c4dab
- index: 2
  name: member_2
  representative: [-0.554734413618031, 0.616094982170619]
  tasks: [dir_166, dir_148, dir_126, dir_144, dir_145, dir_098]
  checkpoint: members/member_2.safetensors
  sha256: d82e046a50b114138583ca48425b81265e384411c6a520372b795d31cd2ee7fa
tasks:
- task_id: dir_313
  split: train
  params: [0.6819983600624986, -0.7313537016191703]
- task_id: dir_265
  split: train
  params: [-0.08715574274765825, -0.9961946980917455]
- task_id: dir_166
  split: train
  params: [-0.9702957262759965, 0.24192189559966773]
- task_id: dir_018
  split: train
  params: [0.9510565162951535, 0.3090169943749474]
- task_id: dir_054
  split: train
  params: [0.5877852522924731, 0.8090169943749475]
- task_id: dir_229
  split: train
  params: [-0.6560590289905073, -0.754709580222772]
- task_id: dir_219
  split: train
  params: [-0.7771459614569708, -0.6293203910498376]
- task_id: dir_354
  split: train
  params: [0.9945218953682733, -0.10452846326765342]
- task_id: dir_273
  split: train
  params: [0.052335956242943946, -0.9986295347545738]
- task_id: dir_204
  split: train
  params: [-0.9135454576426009, -0.4067366430758002]
- task_id: dir_214
  split: train
  params: [-0.8290375725550418, -0.5591929034707467]
- task_id: dir_235
  split: train
  params: [-0.5735764363510464, -0.8191520442889916]
- task_id: dir_195
  split: train
  params: [-0.9659258262890683, -0.2588190451025208]
- task_id: dir_148
  split: train
  params: [-0.848048096156426, 0.5299192642332049]
- task_id: dir_291
  split: train
  params: [0.3583679495453004, -0.9335804264972017]
- task_id: dir_353
  split: train
  params: [0.9925461516413221, -0.12186934340514723]
- task_id: dir_292
  split: train
  params: [0.37460659341591196, -0.9271838545667874]
- task_id: dir_039
  split: train
  params: [0.7771459614569709, 0.6293203910498374]
- task_id: dir_278
  split: train
  params: [0.13917310096006547, -0.9902680687415704]
- task_id: dir_126
  split: train
  params: [-0.587785252292473, 0.8090169943749475]
- task_id: dir_144
  split: train
  params: [-0.8090169943749473, 0.5877852522924732]
- task_id: dir_316
  split: train
  params: [0.7193398003386509, -0.6946583704589976]
- task_id: dir_145
  split: train
  params: [-0.8191520442889919, 0.5735764363510459]
- task_id: dir_290
  split: train
  params: [0.342020143325669, -0.9396926207859083]
- task_id: dir_350
  split: train
  params: [0.984807753012208, -0.1736481776669304]
- task_id: dir_098
  split: train
  params: [-0.13917310096006535, 0.9902680687415704]
- task_id: dir_070
  split: train
  params: [0.3420201433256688, 0.9396926207859083]
- task_id: dir_036
  split: train
  params: [0.8090169943749475, 0.5877852522924731]
- task_id: dir_038
  split: train
  params: [0.7880107536067219, 0.6156614753256583]
- task_id: dir_310
  split: train
  params: [0.6427876096865393, -0.7660444431189781]
uncovered: [dir_018, dir_054, dir_039, dir_070, dir_036, dir_038]
