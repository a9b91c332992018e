format: pacman-committee/1
family: metaworld_mt50_phi3
norm: linf
epsilon: 0.8
k: 3
method: gradient
seed: 0
param_dim: 3072
coverage: 1.0
arrays: {file: params.npz, sha256: 276d37ce5d7128cfed160066d9d7067ab6904ac22387e481928a4d418d66d32c}
members:
- index: 0
  name: member_0
  tasks: [handle-press-side-v3, handle-press-v3, handle-pull-side-v3, handle-pull-v3, lever-pull-v3, pick-place-wall-v3,
    plate-slide-back-side-v3, plate-slide-back-v3, plate-slide-side-v3, plate-slide-v3, stick-pull-v3,
    stick-push-v3, window-close-v3, window-open-v3]
  checkpoint: members/member_0.safetensors
  sha256: 0eebf5ebe89d403467ecb6846eb16de1b798b318232925b7a92e0a5940413b9a
- index: 1
  name: member_1
  tasks: [faucet-open-v3, hammer-v3, hand-insert-v3, peg-insert-side-v3, peg-unplug-side-v3, pick-out-of-hole-v3,
    push-back-v3, push-wall-v3, shelf-place-v3, soccer-v3, sweep-into-v3, sweep-v3]
  checkpoint: members/member_1.safetensors
  sha256: e4501f3b9df3f85d13845113a88334ac01397c84c6a6b3e8fa2b71050e275b8c
- index: 2
  name: member_2
  tasks: [hammer-v3, hand-insert-v3, handle-press-v3, handle-pull-v3, lever-pull-v3, peg-insert-side-v3,
    pick-out-of-hole-v3, pick-place-v3, pick-place-wall-v3, plate-slide-back-side-v3, plate-slide-back-v3,
    plate-slide-side-v3, push-v3, push-wall-v3, reach-v3, reach-wall-v3, shelf-place-v3, soccer-v3, window-close-v3,
    window-open-v3]
  checkpoint: members/member_2.safetensors
  sha256: d852a34510fb53bfb436477523a08bce980b856270d27b54b57fa059646e8578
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
