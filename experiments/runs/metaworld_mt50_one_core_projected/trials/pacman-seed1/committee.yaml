format: pacman-committee/1
family: metaworld_mt50_phi3
norm: linf
epsilon: 0.8
k: 3
method: gradient
seed: 1
param_dim: 3072
coverage: 1.0
arrays: {file: params.npz, sha256: 43dde0b44d8d283853ab9ee1f860ce62aa21497c491da5dc5995c71466f54c9e}
members:
- index: 0
  name: member_0
  tasks: [hammer-v3, hand-insert-v3, handle-press-v3, lever-pull-v3, peg-insert-side-v3, pick-out-of-hole-v3,
    pick-place-v3, pick-place-wall-v3, plate-slide-back-side-v3, plate-slide-back-v3, plate-slide-side-v3,
    push-v3, push-wall-v3, reach-v3, reach-wall-v3, shelf-place-v3, soccer-v3, window-close-v3, window-open-v3]
  checkpoint: members/member_0.safetensors
  sha256: 36289e940766d7821310f1c2cbe9a93dcfafd8701988c272ffca6cec8b4350a4
- index: 1
  name: member_1
  tasks: [handle-press-side-v3, handle-press-v3, handle-pull-side-v3, handle-pull-v3, lever-pull-v3, pick-place-wall-v3,
    plate-slide-back-side-v3, plate-slide-back-v3, plate-slide-side-v3, plate-slide-v3, stick-pull-v3,
    stick-push-v3, window-close-v3, window-open-v3]
  checkpoint: members/member_1.safetensors
  sha256: e9f3f3cd44e73d932ee33a786a38c5a680baaf014560a7764801aafb0a4adb0f
- index: 2
  name: member_2
  tasks: [faucet-open-v3, hammer-v3, hand-insert-v3, peg-insert-side-v3, peg-unplug-side-v3, pick-out-of-hole-v3,
    push-back-v3, push-wall-v3, shelf-place-v3, soccer-v3, sweep-into-v3, sweep-v3]
  checkpoint: members/member_2.safetensors
  sha256: 72467d9a7d6aa7d2a3326126fb60b264742114e818007402e21c4ead042ab465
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
