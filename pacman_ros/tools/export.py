"""pacman-export --onnx COMMITTEE: every member of a trained committee as ONNX, beside its checkpoint.

Each members/member_<k>.onnx is built from the validated checkpoint (policy/onnx_member.py): one input, the
observation followed by the task parameters, one output of actions, float32 (``--dtype float64`` on request),
the normalisation and the action bounds inside the graph, the committee's control period in its metadata (the
contract's ``control_period_s`` and a plain ``control_period_s`` entry). Before anything is written each graph is
loaded back through the same checks a policy node runs and compared with Policy.act on observations recorded from
the member acting in its simulator: within 1e-5 of the action's half-range in float32 (1e-9 in float64). Then the
ONNX files are written atomically and the manifest lists them with their sha256. A member that cannot be exported
stops the export with the reason and nothing is written.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from pacman_ros.committee.control_period import control_period
from pacman_ros.committee.directory import atomic_write, checkpoint_path, member_onnx_name, sha256_bytes
from pacman_ros.committee.manifest import ManifestError, MemberEntry, load_manifest, write_manifest
from pacman_ros.policy.checkpoint import CheckpointError, CheckpointMeta, read_checkpoint
from pacman_ros.policy.inference import Policy
from pacman_ros.policy.onnx_member import DTYPES, OnnxPolicy, build_onnx, load_onnx_bytes
from pacman_ros.sim.env import make_env
from pacman_ros.tasks.family import DescriptorError, Task, TaskFamily
from pacman_ros.tasks.registry import get_family

RECORDED_STEPS = 256  # observations recorded per member for the parity check
TOLERANCE = {"float32": 1e-5, "float64": 1e-9}  # of the action's half-range: float32 rounding, float64 summation order


def recorded_observations(family: TaskFamily, task: Task, policy: Policy, steps: int = RECORDED_STEPS) -> np.ndarray:
    """(steps, obs_dim) observations of ``policy`` acting on ``task`` in the family's simulator (episodes restart)."""
    rows: list[np.ndarray] = []
    with make_env(family, task, seed=0) as env:
        while len(rows) < steps:
            obs, _ = env.reset(seed=len(rows))
            done = False
            while not done and len(rows) < steps:
                rows.append(obs)
                obs, _, terminated, truncated, _ = env.step(policy.act(obs, task.params))
                done = terminated or truncated
    return np.stack(rows)


def parity_gap(onnx_policy: OnnxPolicy, policy: Policy, obs: np.ndarray, params: np.ndarray) -> float:
    """The largest difference of the two backends' actions on ``obs``, as a fraction of the action's half-range."""
    meta = policy.meta
    half_range = (np.array(meta.action_high) - np.array(meta.action_low)) / 2
    return float(np.max(np.abs(onnx_policy.act(obs, params) - policy.act(obs, params)) / half_range))


def checked_onnx(
    meta: CheckpointMeta,
    tensors: Mapping[str, np.ndarray],
    sha: str,
    family: TaskFamily,
    task: Task,
    dtype: str,
    where: str,
    control_period_s: float | None = None,
) -> bytes:
    """The member's ONNX bytes (the committee's control period in their metadata where known), once they load as a
    policy node loads them and act as Policy.act does on recorded observations of ``task``; CheckpointError naming
    ``where`` otherwise."""
    data = build_onnx(meta, tensors, sha, dtype, control_period_s)
    runtime = load_onnx_bytes(data, where, family, source_sha256=sha)
    policy = Policy(meta, tensors, sha)
    gap = parity_gap(runtime, policy, recorded_observations(family, task, policy), task.params)
    if not gap <= TOLERANCE[dtype]:
        raise CheckpointError(
            f"{where}: the {dtype} ONNX graph differs from Policy.act by {gap:g} of the action range "
            f"(> {TOLERANCE[dtype]:g})"
        )
    return data


def member_task(family: TaskFamily, member: MemberEntry) -> Task:
    """A task the member serves, to record its observations on: its first, or the family's first training task."""
    known = [t for t in member.tasks if family.names_task(t)]
    return family.get_task(known[0]) if known else family.tasks("train")[0]


def export_onnx(committee: str | Path, dtype: str = "float32") -> list[Path]:
    """Write members/member_<k>.onnx for every member and list them in the manifest; the ONNX paths."""
    committee = Path(committee)
    manifest = load_manifest(committee)
    family = get_family(manifest.family)
    period = control_period(manifest)
    built: list[tuple[str, bytes]] = []
    for member in manifest.members:
        source = checkpoint_path(committee, member)
        meta, tensors, sha = read_checkpoint(
            source, family=family.name, obs_dim=family.obs_dim, act_dim=family.action_dim, param_dim=family.param_dim
        )
        data = checked_onnx(meta, tensors, sha, family, member_task(family, member), dtype, str(source), period)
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
    p.add_argument(
        "--dtype", choices=tuple(DTYPES), default="float32", help="element type of the graphs (default float32)"
    )
    args = p.parse_args(argv)
    try:
        paths = export_onnx(args.committee, args.dtype)
    except (ManifestError, CheckpointError, DescriptorError) as err:
        print(f"pacman-export: {err}", file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
