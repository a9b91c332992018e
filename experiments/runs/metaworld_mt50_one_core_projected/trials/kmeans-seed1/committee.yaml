format: pacman-committee/1
family: metaworld_mt50_phi3
norm: linf
epsilon: 0.8
k: 3
method: kmeans
seed: 1
param_dim: 3072
coverage: 0.9
arrays: {file: params.npz, sha256: 12d671ef83c2c1e88ca0d35f0e5cb265aca8322f545e3ac9a9491966e1a31fea}
members:
- index: 0
  name: member_0
  tasks: [hammer-v3, hand-insert-v3, handle-press-v3, lever-pull-v3, peg-insert-side-v3, pick-out-of-hole-v3,
    pick-place-wall-v3, plate-slide-back-side-v3, plate-slide-back-v3, plate-slide-side-v3, shelf-place-v3,
    window-close-v3, window-open-v3]
  checkpoint: members/member_0.safetensors
  sha256: 2ad7a276af5225cb1a3f7bb39f32550c8a5a1baf67b269bbf429d69b641d437f
- index: 1
  name: member_1
  tasks: [handle-press-side-v3, handle-press-v3, handle-pull-side-v3, handle-pull-v3, lever-pull-v3, plate-slide-back-v3,
    plate-slide-side-v3, plate-slide-v3, stick-pull-v3, stick-push-v3]
  checkpoint: members/member_1.safetensors
  sha256: 939b93a1789ea4a6606f310af5a5af4aa91aa0837b8cc63b2819d6bcf33aa56c
- index: 2
  name: member_2
  tasks: [hand-insert-v3, peg-insert-side-v3, pick-out-of-hole-v3, pick-place-v3, pick-place-wall-v3,
    push-back-v3, push-v3, push-wall-v3, reach-wall-v3, shelf-place-v3, soccer-v3, sweep-into-v3, sweep-v3]
  checkpoint: members/member_2.safetensors
  sha256: 492dff5d9cab25320bd702bfc8c1e92a0d12b699481ac3e0d2b33f1ea4256b90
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
uncovered: [faucet-open-v3, peg-unplug-side-v3, reach-v3]
