format: pacman-committee/1
family: metaworld_mt50_phi3
norm: linf
epsilon: 0.8
k: 3
method: kmeans
seed: 2
param_dim: 3072
coverage: 0.8666666666666667
arrays: {file: params.npz, sha256: bfd14b2d6edd64affd87b2f1f212cd6636ef94fc860367d65dd8adb27b930738}
members:
- index: 0
  name: member_0
  tasks: [handle-press-side-v3, handle-press-v3, handle-pull-side-v3, handle-pull-v3, lever-pull-v3, plate-slide-side-v3,
    stick-pull-v3, stick-push-v3, window-open-v3]
  checkpoint: members/member_0.safetensors
  sha256: ab1940e58b5d5bdd6a3538b5d614f5b55015f95605f4db6094c7e633fc3eaa66
- index: 1
  name: member_1
  tasks: [hand-insert-v3, peg-insert-side-v3, pick-out-of-hole-v3, pick-place-v3, pick-place-wall-v3,
    push-back-v3, push-v3, push-wall-v3, reach-wall-v3, shelf-place-v3, soccer-v3, sweep-into-v3, sweep-v3]
  checkpoint: members/member_1.safetensors
  sha256: feeea19eb8316dee335e5993a1d768b4e793654e1e9372d3d5901af20f68ea8d
- index: 2
  name: member_2
  tasks: [hammer-v3, hand-insert-v3, handle-press-v3, lever-pull-v3, peg-insert-side-v3, pick-out-of-hole-v3,
    pick-place-wall-v3, plate-slide-back-side-v3, plate-slide-back-v3, plate-slide-side-v3, shelf-place-v3,
    window-close-v3, window-open-v3]
  checkpoint: members/member_2.safetensors
  sha256: fa4d9e6815d1ce8b80f01d096bed62d8983184393b21ed2b652e6d20a9cff96b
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
uncovered: [faucet-open-v3, peg-unplug-side-v3, plate-slide-v3, reach-v3]
