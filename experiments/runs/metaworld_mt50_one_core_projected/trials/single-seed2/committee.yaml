format: pacman-committee/1
family: metaworld_mt50_phi3
norm: linf
epsilon: 1.2313948547456748
k: 1
method: kmeans
seed: 2
param_dim: 3072
coverage: 1.0
arrays: {file: params.npz, sha256: 67573c514fe3e36c50ed28665e7cb8b3b7040a46f1f7f25d965f4c1e0968a819}
members:
- index: 0
  name: member_0
  tasks: [faucet-open-v3, hammer-v3, hand-insert-v3, handle-press-side-v3, handle-press-v3, handle-pull-side-v3,
    handle-pull-v3, lever-pull-v3, peg-insert-side-v3, peg-unplug-side-v3, pick-out-of-hole-v3, pick-place-v3,
    pick-place-wall-v3, plate-slide-back-side-v3, plate-slide-back-v3, plate-slide-side-v3, plate-slide-v3,
    push-back-v3, push-v3, push-wall-v3, reach-v3, reach-wall-v3, shelf-place-v3, soccer-v3, stick-pull-v3,
    stick-push-v3, sweep-into-v3, sweep-v3, window-close-v3, window-open-v3]
  checkpoint: members/member_0.safetensors
  sha256: 45e52e1edf11e23b1bbbd6744bb3c4ba1bda6381a650024b84a2fe930b294ad0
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
