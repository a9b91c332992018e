"""python -m pacman_ros.tools.split_members COMMITTEE...: move the training state out of old member files.

Member files written before the split held the critics, targets and temperature beside the actor. They
still load everywhere, but a robot then copies several times what it runs. This rewrites each such member
as its member file (actor and normaliser) and the training-state file beside it, the same numbers, and the
manifest with the new sha256. A member already split is left as it is; nothing is written for a committee
that does not validate. A member with an ONNX export is refused: the export names its source's sha256, so
split first and run pacman-export --onnx again.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pacman_ros.committee.directory import checkpoint_path, sha256_file
from pacman_ros.committee.manifest import ManifestError, load_manifest, write_manifest
from pacman_ros.policy.checkpoint import CheckpointError, read_checkpoint, save_member_files, split_training


def split_committee(directory: Path) -> int:
    """Split every member of the committee in ``directory`` that still holds its training state; how many."""
    manifest = load_manifest(directory)
    members = [(m, *read_checkpoint(checkpoint_path(directory, m))) for m in manifest.members if m.checkpoint]
    todo = [(m, meta, tensors) for m, meta, tensors, _ in members if split_training(tensors)[1]]
    for m, _, _ in todo:
        if m.onnx is not None:
            raise ManifestError(
                f"{directory}: member {m.index} has an ONNX export built from the unsplit file; remove it from "
                "the manifest, split, then run pacman-export --onnx again"
            )
    for m, meta, tensors in todo:
        m.sha256 = sha256_file(save_member_files(checkpoint_path(directory, m), meta, tensors))
    if todo:
        write_manifest(directory, manifest)
    return len(todo)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m pacman_ros.tools.split_members", description=__doc__.split("\n")[0])
    p.add_argument("committees", nargs="+", type=Path, help="committee directories (holding committee.yaml)")
    args = p.parse_args(argv)
    for directory in args.committees:
        try:
            n = split_committee(directory)
        except (ManifestError, CheckpointError) as err:
            print(f"split_members: {err}", file=sys.stderr)
            return 2
        print(f"{directory}: {n} member(s) split" if n else f"{directory}: already split")
    return 0


if __name__ == "__main__":
    sys.exit(main())
