"""The cover comparison over task draws (issue 30 item 4): held-out coverage per method and draw, and the
forward/backward count of targets sent to a member trained only on the other direction."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pacman_ros.experiments.cover_draws import DrawFamily, one_draw, run_draws


def test_a_target_sent_to_a_member_of_the_other_direction_is_counted() -> None:
    train, test = np.array([[-0.5], [-0.4], [2.0]]), np.array([[0.3], [1.95]])
    family = DrawFamily("toy", 2, 0.1, "gia", lambda seed: (train, test), signed=True)
    pacman = one_draw(family, 0)["pacman"]
    # the cover's members sit at the backward pair and at 2.0: the forward 0.3 is nearest the backward one
    assert pacman == {"held_out_covered": 0.5, "other_direction": 0.5, "both_directions": 0.0}


def test_draws_of_a_family_write_results_and_a_plot(tmp_path: Path) -> None:
    run_draws(2, ["halfcheetah_fwdback"], tmp_path, progress=False)
    doc = json.loads((tmp_path / "results.json").read_text())
    methods = doc["families"]["halfcheetah_fwdback"]["methods"]
    assert set(methods) == {"pacman", "kmeans", "random"}
    for keys in methods.values():
        assert set(keys) == {"held_out_covered", "other_direction", "both_directions"}
        assert all(0.0 <= v <= 1.0 for v in keys["held_out_covered"]["per_draw"]) and keys["held_out_covered"]["n"] == 2
    assert "| halfcheetah_fwdback | 3 | 1.0 | pacman (gia) |" in (tmp_path / "results.md").read_text()
    assert (tmp_path / "cover_draws.png").stat().st_size > 0
