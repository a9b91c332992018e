format: pacman-committee/1
family: metaworld_mt50
norm: linf
epsilon: 0.101
k: 3
method: gradient
seed: 0
param_dim: 384
coverage: 1.0
arrays: {file: params.npz, sha256: c4542ce89b5bea1636f360f8273c433827ee152b56e82381d88ba4a89143266e}
members:
- index: 0
  name: member_0
  tasks: [hammer-v3, hand-insert-v3, handle-pull-v3, peg-insert-side-v3, peg-unplug-side-v3, pick-out-of-hole-v3,
    shelf-place-v3, sweep-into-v3]
  checkpoint: members/member_0.safetensors
  sha256: afe33c8ddcca56b7823b584156fb1700c538cbbeeb7ed8ed657e0a4fe64de013
- index: 1
  name: member_1
  tasks: [faucet-open-v3, handle-press-side-v3, handle-press-v3, handle-pull-side-v3, handle-pull-v3,
    lever-pull-v3, plate-slide-back-side-v3, plate-slide-back-v3, plate-slide-side-v3, plate-slide-v3,
    window-close-v3, window-open-v3]
  checkpoint: members/member_1.safetensors
  sha256: d30c7eb7ed017b1fb425ba32a13903012e070366693533c123b5c53b35221dfa
- index: 2
  name: member_2
  tasks: [pick-place-v3, pick-place-wall-v3, push-back-v3, push-v3, push-wall-v3, reach-v3, reach-wall-v3,
    shelf-place-v3, soccer-v3, stick-pull-v3, stick-push-v3, sweep-v3]
  checkpoint: members/member_2.safetensors
  sha256: 9b1d2e5869ab790be031b3ca10f36d3592d4c2c5d2d97ca0ccb5910bc1ba60eb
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
