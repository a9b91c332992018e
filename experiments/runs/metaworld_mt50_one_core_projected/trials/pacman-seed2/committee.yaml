format: pacman-committee/1
family: metaworld_mt50_phi3
norm: linf
epsilon: 0.8
k: 3
method: gradient
seed: 2
param_dim: 3072
coverage: 1.0
arrays: {file: params.npz, sha256: 02b07206f94b4a5d83a50cac9668dbc88e951bab71bf867d7c38f69536c368c4}
members:
- index: 0
  name: member_0
  tasks: [handle-press-side-v3, handle-press-v3, handle-pull-side-v3, handle-pull-v3, lever-pull-v3, pick-place-v3,
    pick-place-wall-v3, plate-slide-back-v3, plate-slide-side-v3, plate-slide-v3, push-v3, stick-pull-v3,
    stick-push-v3, window-close-v3, window-open-v3]
  checkpoint: members/member_0.safetensors
  sha256: 68d8f9ea2d4cd7341d9278b8c5b7bd96e30be43be934a7b7a9d3e997816abaa1
- index: 1
  name: member_1
  tasks: [handle-press-v3, handle-pull-v3, lever-pull-v3, peg-insert-side-v3, pick-out-of-hole-v3, pick-place-wall-v3,
    plate-slide-back-side-v3, plate-slide-back-v3, plate-slide-side-v3, plate-slide-v3, reach-v3, reach-wall-v3,
    window-close-v3, window-open-v3]
  checkpoint: members/member_1.safetensors
  sha256: 12a61897093c969560b37ec14757a29a9d05830ce19511c7663b68eac1f21f9a
- index: 2
  name: member_2
  tasks: [faucet-open-v3, hammer-v3, hand-insert-v3, peg-insert-side-v3, peg-unplug-side-v3, pick-out-of-hole-v3,
    push-back-v3, push-wall-v3, shelf-place-v3, soccer-v3, sweep-into-v3, sweep-v3]
  checkpoint: members/member_2.safetensors
  sha256: cddcfe83d391c0dd92a5f6a3e8c23f45446121c193557193ac5896265216f15b
tasks:
- {task_id: faucet-open-v3, split: train}
- {task_id: hammer-v3, split: train}
- {task_id: hand-insert-v3, split: train}
- {task_id: handle-press-side-v3, split: train}
- {task_id: handle-press-v3, split: train}
- {task_id: handle-pull-side-v3, split: train}
- {task_id: handle-pull-v3, split: train}
- {task_id: lever-pull-v3, split: train}
- {task_id: peg-insert-side-v3, split: train}
- {task_id: peg-unplug-side-v3, split: train}
- {task_id: pick-out-of-hole-v3, split: train}
- {task_id: pick-place-v3, split: train}
- {task_id: pick-place-wall-v3, split: train}
- {task_id: plate-slide-back-side-v3, split: train}
- {task_id: plate-slide-back-v3, split: train}
- {task_id: plate-slide-side-v3, split: train}
- {task_id: plate-slide-v3, split: train}
- {task_id: push-back-v3, split: train}
- {task_id: push-v3, split: train}
- {task_id: push-wall-v3, split: train}
- {task_id: reach-v3, split: train}
- {task_id: reach-wall-v3, split: train}
- {task_id: shelf-place-v3, split: train}
- {task_id: soccer-v3, split: train}
- {task_id: stick-pull-v3, split: train}
- {task_id: stick-push-v3, split: train}
- {task_id: sweep-into-v3, split: train}
- {task_id: sweep-v3, split: train}
- {task_id: window-close-v3, split: train}
- {task_id: window-open-v3, split: train}
uncovered: []
