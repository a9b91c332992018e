"""Per-action latency of the policy node's two backends in one run: numpy (Policy.act) and onnx (onnxruntime,
one thread), on the same member and the same observations, one action at a time as a node computes them.

The member is the shipped HalfCheetahVel committee's member 0 when it is there (its ONNX export is built in a
temporary folder, the committee is not touched), otherwise a random-init member of the same shape. The
backends alternate in blocks so that load on a shared machine hits both alike.

    .venv/bin/python bench/bench_onnx.py [--committee committees/halfcheetah_vel] [--actions 5000]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from pacman_ros.committee.directory import MANIFEST_NAME, checkpoint_path
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.policy.checkpoint import read_checkpoint
from pacman_ros.policy.inference import Policy
from pacman_ros.policy.onnx_member import build_onnx, load_onnx_member
from pacman_ros.tasks.registry import get_family

BLOCK = 250


def member_source(committee: Path, scratch: Path) -> Path:
    if (committee / MANIFEST_NAME).is_file():
        manifest = load_manifest(committee)
        return checkpoint_path(committee, manifest.members[0])
    from pacman_ros.rl.ensemble_checkpoint import init_policy_checkpoint

    return init_policy_checkpoint(
        scratch / "member.safetensors", family="halfcheetah_vel", obs_dim=17, act_dim=6, param_dim=1, seed=0
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--committee", type=Path, default=Path("committees/halfcheetah_vel"))
    p.add_argument("--actions", type=int, default=5000)
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        source = member_source(args.committee, Path(scratch))
        meta, tensors, sha = read_checkpoint(source)
        onnx_file = Path(scratch) / "member.onnx"
        onnx_file.write_bytes(build_onnx(meta, tensors, sha))
        backends = {
            "numpy": Policy(meta, tensors, sha),
            "onnx": load_onnx_member(onnx_file, get_family(meta.family), source_sha256=sha),
        }
        rng = np.random.default_rng(0)
        obs = rng.normal(size=(args.actions, meta.obs_dim)) * np.array(meta.obs_std) + np.array(meta.obs_mean)
        params = rng.uniform(0, 3, size=(args.actions, meta.param_dim))
        times: dict[str, list[float]] = {name: [] for name in backends}
        for policy in backends.values():  # warm-up
            for i in range(50):
                policy.act(obs[i], params[i])
        for start in range(0, args.actions, BLOCK):
            for name, policy in backends.items():
                for i in range(start, min(start + BLOCK, args.actions)):
                    t0 = time.perf_counter_ns()
                    policy.act(obs[i], params[i])
                    times[name].append((time.perf_counter_ns() - t0) / 1000)
        gap = float(np.max(np.abs(backends["onnx"].act(obs, params) - backends["numpy"].act(obs, params))))
    rows = {
        name: {"p50_us": round(float(np.percentile(t, 50)), 1), "p99_us": round(float(np.percentile(t, 99)), 1)}
        for name, t in times.items()
    }
    print(f"member {source} (hidden {list(meta.hidden)}), {args.actions} actions per backend, one at a time")
    for name, row in rows.items():
        print(f"  {name:<6} p50 {row['p50_us']:8.1f} us   p99 {row['p99_us']:8.1f} us")
    print(f"  largest |onnx - numpy| over the batch: {gap:.3g}")
    print(json.dumps({"member": str(source), "actions": args.actions, "backends": rows, "max_abs_diff": gap}))


if __name__ == "__main__":
    main()
