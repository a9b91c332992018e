"""The exact-resume check the training tests share: a run saved, resumed and finished equals a straight run."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from pacman_ros.committee.directory import RESUME_NAME, checkpoint_path, training_state_path
from pacman_ros.committee.manifest import load_manifest
from pacman_ros.rl.resume import read_resume


def assert_halves_match(
    train: Callable[[Path, int], None], straight: Path, halves: Path, steps: int
) -> tuple[dict[str, Any], dict[str, torch.Tensor]]:
    """Train ``halves`` to steps // 2 and on to ``steps`` (``straight`` has trained to ``steps``); assert equal
    member files, training states and resume states (weights, optimiser moments, replay, RNGs, envs); return
    straight's state."""
    train(halves, steps // 2)
    train(halves, steps)
    for m in load_manifest(straight).members:
        assert checkpoint_path(straight, m).read_bytes() == checkpoint_path(halves, m).read_bytes()
        a_state, b_state = (training_state_path(checkpoint_path(d, m)) for d in (straight, halves))
        assert a_state.read_bytes() == b_state.read_bytes()
    (doc_a, a), (doc_b, b) = read_resume(straight / RESUME_NAME), read_resume(halves / RESUME_NAME)
    assert a.keys() == b.keys()
    for name in a:
        assert torch.equal(a[name], b[name]), name
    # log_bytes is where the training log ends, and the log's wall_s column is wall-clock time: its width
    # (9.87 against 10.12 s) is the one thing two runs may differ in.
    assert {k: v for k, v in doc_a.items() if k != "log_bytes"} == {k: v for k, v in doc_b.items() if k != "log_bytes"}
    return doc_a, a
