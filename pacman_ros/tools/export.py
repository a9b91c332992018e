"""pacman-export --onnx COMMITTEE: every member of a trained committee as ONNX, beside its checkpoint.

Each members/member_<k>.onnx is built from the validated checkpoint (policy/onnx_member.py), loaded
back through the same checks a policy node runs, and compared with Policy.act on random inputs before
anything is written. Then the ONNX files are written atomically and the manifest lists them with their
sha256. A member that cannot be exported stops the export with the reason and nothing is written.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from pacman_ros.committee.directory import atomic_write, checkpoint_path, member_onnx_name, sha256_bytes
from pacman_ros.committee.manifest import ManifestError, load_manifest, write_manifest
from pacman_ros.policy.checkpoint import CheckpointError, read_checkpoint
from pacman_ros.policy.inference import Policy
from pacman_ros.policy.onnx_member import build_onnx, load_onnx_member
from pacman_ros.tasks.registry import get_family

CHECK_SAMPLES = 256
TOLERANCE = 1e-9  # both compute in float64 from the same weights: only the order of additions differs


def export_onnx(committee: str | Path) -> list[Path]:
    """Write members/member_<k>.onnx for every member and list them in the manifest; the ONNX paths."""
    committee = Path(committee)
    manifest = load_manifest(committee)
    family = get_family(manifest.family)
    built: list[tuple[str, bytes]] = []
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as scratch:
        for member in manifest.members:
            source = checkpoint_path(committee, member)
            meta, tensors, sha = read_checkpoint(
                source,
                family=family.name,
                obs_dim=family.obs_dim,
                act_dim=family.action_dim,
                param_dim=family.param_dim,
            )
            data = build_onnx(meta, tensors, sha)
            probe = Path(scratch) / f"member_{member.index}.onnx"
            probe.write_bytes(data)
            runtime = load_onnx_member(probe, family, source_sha256=sha)
            obs = rng.normal(size=(CHECK_SAMPLES, meta.obs_dim)) * np.array(meta.obs_std) + np.array(meta.obs_mean)
            params = rng.normal(size=(CHECK_SAMPLES, meta.param_dim))
            gap = float(np.max(np.abs(runtime.act(obs, params) - Policy(meta, tensors, sha).act(obs, params))))
            if not gap <= TOLERANCE:
                raise CheckpointError(f"{source}: the ONNX graph differs from Policy.act by {gap:g} (> {TOLERANCE:g})")
            built.append((member_onnx_name(member.index), data))
    paths = []
    for member, (relative, data) in zip(manifest.members, built):
        atomic_write(committee / relative, data)
        member.onnx, member.onnx_sha256 = relative, sha256_bytes(data)
        paths.append(committee / relative)
    write_manifest(committee, manifest)
    return paths


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="pacman-export", description=__doc__.split("\n\n")[0])
    p.add_argument("committee", help="committee directory (committee.yaml and one checkpoint per member)")
    p.add_argument("--onnx", action="store_true", required=True, help="export every member as ONNX")
    args = p.parse_args(argv)
    try:
        paths = export_onnx(args.committee)
    except (ManifestError, CheckpointError) as err:
        print(f"pacman-export: {err}", file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
