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
  sha256: 48f84dda1e942714b10ca4c941887fefe9c69cb2962f58314a02f25ae8d31cf2
- index: 1
  name: member_1
  tasks: [faucet-open-v3, hammer-v3, hand-insert-v3, peg-insert-side-v3, peg-unplug-side-v3, pick-out-of-hole-v3,
    push-back-v3, push-wall-v3, shelf-place-v3, soccer-v3, sweep-into-v3, sweep-v3]
  checkpoint: members/member_1.safetensors
  sha256: 8d19344864cf6eedd011a2e845d373de56143dd691787ab5c8df665ae5e84db3
- index: 2
  name: member_2
  tasks: [hammer-v3, hand-insert-v3, handle-press-v3, handle-pull-v3, lever-pull-v3, peg-insert-side-v3,
    pick-out-of-hole-v3, pick-place-v3, pick-place-wall-v3, plate-slide-back-side-v3, plate-slide-back-v3,
    plate-slide-side-v3, push-v3, push-wall-v3, reach-v3, reach-wall-v3, shelf-place-v3, soccer-v3, window-close-v3,
    window-open-v3]
  checkpoint: members/member_2.safetensors
  sha256: f7943596ad4f6d25314f24ca9d204fd9abc3d19c24a3b3d134271b4306453941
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
